// One face square in, 68 landmarks out: crop, normalise, run the int8 network, map back to pixels.
#pragma once

#include "core/base/image.hpp"
#include "core/face/face_types.hpp"
#include "core/nn/landmark_net.hpp"

#include <memory>
#include <vector>

namespace moodcam {

class LandmarkEstimator
{
public:
	// Loads the int8 network from a model file; kernels picks the code path (default: fastest).
	static Result<std::unique_ptr<LandmarkEstimator>> load(const nn::ModelFile &model,
							       const nn::KernelSet &kernels = nn::bestKernels());

	// Allocation-free. Landmarks in frame pixels.
	void estimate(const ImageView &frame, const FaceSquare &square, Landmarks &out) noexcept;
	const nn::KernelSet &kernels() const noexcept { return net_->kernels(); }

private:
	std::unique_ptr<nn::LandmarkNetS8> net_;
	std::vector<float> rgb_;
};

// Maps the network's [0, 1] outputs of `square` to frame pixels.
void landmarksFromOutput(const float *out, const FaceSquare &square, Landmarks &landmarks) noexcept;

} // namespace moodcam
