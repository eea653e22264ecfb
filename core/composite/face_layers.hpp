// Builds a frame's FaceLayers: the source and target meshes posed, the mouth loop, the region.
#pragma once

#include "core/composite/compositor.hpp"
#include "core/fit/face_model.hpp"
#include "core/fit/posed_face.hpp"
#include "core/transform/transform_result.hpp"

#include <vector>

namespace moodcam::composite {

// The mesh's boundary loop around the mouth opening: of the loops of edges used by one triangle
// only, the one whose centroid (neutral mesh) is nearest the mean of the inner-lip landmark
// vertices (iBUG 60–67). Ordered around the loop. Fails when the mesh has no closed loop there.
[[nodiscard]] Result<std::vector<int>> findMouthLoop(const fit::FaceModel &model);

// The smallest rectangle whose sides are multiples of `multiple` that holds `box` grown by
// `margin` on every side, moved (not cut) to lie inside width × height; cut only where the frame
// itself is smaller. Empty for an empty box.
PixelRect alignedRegion(float minX, float minY, float maxX, float maxY, int margin, int multiple, int width, int height) noexcept;

class FaceLayerBuilder
{
public:
	// Allocates; the model must outlive the builder.
	[[nodiscard]] Status configure(const fit::FaceModel &model, const CompositorSettings &settings);

	// Poses the source (transform.source) and target (transform.expression) meshes in the
	// transform's pose for `identity`, and sets the region around the target mesh's projection
	// (with the source mouth), padded by 2^levels pixels. False when the face projects nowhere
	// in the frame (behind the camera or outside it). No heap.
	bool build(const fit::IdentityVector &identity, const transform::TransformResult &transform, const fit::Appearance &appearance,
		   unsigned appearanceGeneration, float fade, FaceLayers &out) noexcept;

	std::span<const int> mouthLoop() const noexcept { return mouthLoop_; }

private:
	const fit::FaceModel *model_ = nullptr;
	CompositorSettings settings_;
	fit::PosedFace source_, target_;
	std::vector<int> mouthLoop_;
};

} // namespace moodcam::composite
