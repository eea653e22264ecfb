// Builds a frame's FaceLayers: the source and target meshes posed, the hole loops, the region.
#pragma once

#include "core/composite/compositor.hpp"
#include "core/face/face_types.hpp"
#include "core/fit/face_model.hpp"
#include "core/fit/posed_face.hpp"
#include "core/transform/transform_result.hpp"

#include <vector>

namespace moodcam::composite {

// The mesh's openings, each a boundary loop (edges used by one triangle only) ordered around it.
struct FaceHoles {
	std::vector<int> mouth; // inner lips
	std::vector<int> rightEye, leftEye; // the person's right and left; empty without eye openings
};

// Of the closed boundary loops, the mouth is the one whose centroid (neutral mesh) is nearest the
// mean of the inner-lip landmark vertices (iBUG 60–67), and each eye the one nearest the mean of
// that eye's landmark vertices (36–41, 42–47), when that is no farther than 2 cm (else the mesh
// has no opening there: it may model the eyeballs, or close the lids). Fails when the mesh has no
// closed loop at the mouth.
[[nodiscard]] Result<FaceHoles> findFaceHoles(const fit::FaceModel &model);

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
	// (with the source holes), padded by 2^levels pixels. False when the face projects nowhere
	// in the frame (behind the camera or outside it). `seen`, when given, are the landmarks found
	// in the frame composited: the drawn mouth interior sits between its inner lips as the warp
	// moves them. `neutral`, the person's learnt neutral, lays both meshes on the face seen (see
	// PosedFace::pose). No heap.
	bool build(const fit::IdentityVector &identity, const transform::TransformResult &transform, const fit::Appearance &appearance,
		   unsigned appearanceGeneration, float fade, FaceLayers &out, const Landmarks *seen = nullptr,
		   const fit::LandmarkOffsets *neutral = nullptr) noexcept;

	const FaceHoles &holes() const noexcept { return holes_; }

private:
	void setMouthInterior(const render::Camera &camera, const fit::Appearance &appearance, unsigned appearanceGeneration,
			      const Landmarks *seen, MouthInterior &out) noexcept;

	const fit::FaceModel *model_ = nullptr;
	CompositorSettings settings_;
	fit::PosedFace source_, target_;
	FaceHoles holes_;
	std::vector<float> mouthLining_; // per vertex
	Eigen::Vector3f skin_ = Eigen::Vector3f::Zero(); // mean albedo of the appearance, RGB
	unsigned skinGeneration_ = 0;
	bool skinKnown_ = false;
};

} // namespace moodcam::composite
