// The fitted face as a mesh in camera space, ready for the rasterizer (appearance, overlays, compositing).
#pragma once

#include "core/fit/face_fitter.hpp"
#include "core/fit/face_model.hpp"
#include "core/fit/landmark_spread.hpp"
#include "core/render/rasterizer.hpp"

#include <vector>

namespace moodcam::fit {

class PosedFace
{
public:
	// Allocates the vertex buffers; the model must outlive this object.
	[[nodiscard]] Status configure(const FaceModel &model);
	// M = R·(N + ΣuΔI + ΣvΔE + O) + T for the fit's pose and expression, with vertex normals. O is
	// the person's own face at the inner lips (`neutral`, the fitter's learnt neutral) spread over
	// the lips (LandmarkSpread), so that they lie where the camera sees them; none without it.
	// No heap.
	void pose(const IdentityVector &identity, const ExpressionVector &expression, const FitResult &fit,
		  const LandmarkOffsets *neutral = nullptr) noexcept;
	// Camera of the fit for a frame of this size (principal point at the centre).
	static render::Camera camera(const FitResult &fit, int width, int height) noexcept;

	render::MeshView view() const noexcept;
	std::span<const Eigen::Vector3f> positions() const noexcept { return positions_; }

private:
	const FaceModel *model_ = nullptr;
	std::vector<float> identity_, expression_;
	std::vector<Eigen::Vector3f> shape_, positions_, normals_;
	LandmarkSpread spread_;
};

} // namespace moodcam::fit
