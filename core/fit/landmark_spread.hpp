// The person's own face at the landmarks, carried to the whole mesh.
#pragma once

#include "core/base/status.hpp"
#include "core/fit/face_model.hpp"

#include <Eigen/Core>
#include <array>
#include <vector>

namespace moodcam::fit {

// Per landmark, an offset in model space (cm) that the person's face adds to the model's point.
using LandmarkOffsets = std::array<Eigen::Vector3f, kNumLandmarks>;

// Per vertex, the few nearest inner-lip landmarks (iBUG 60–67) along the mesh's surface and their
// weights. Along the surface, not through space: the lips touch at rest, and a vertex of the upper
// lip must follow the upper lip's landmarks. The inner lips are where a person's own face departs
// from the model's point in a way the warp cannot carry: a user who starts with the lips parted
// has them closed by the learnt neutral, and the mesh's lips then cross where the camera sees them
// apart. Elsewhere the model's own point serves.
class LandmarkSpread
{
public:
	static constexpr int kNearest = 4;
	static constexpr int kFirst = 60, kLast = 67; // the landmarks spread
	// Weight in full up to `full` cm from the nearest landmark, fading to 0 at `reach` cm.
	// Allocates.
	[[nodiscard]] Status configure(const FaceModel &model, float full = 0.5f, float reach = 1.5f);

	// out[k] += the offsets spread to vertex k: at a landmark's vertex its own offset, between
	// landmarks an inverse-distance blend of the nearest, fading out away from them. No heap.
	void add(const LandmarkOffsets &offsets, std::span<Eigen::Vector3f> out) const noexcept;

private:
	struct Near {
		std::array<int, kNearest> landmark {};
		std::array<float, kNearest> weight {};
	};
	std::vector<int> vertices_; // the vertices within reach of a landmark
	std::vector<Near> near_; // one per entry of vertices_
};

} // namespace moodcam::fit
