// Landmark estimation for one face square.
#include "core/face/landmark_estimator.hpp"

#include "core/face/face_crop.hpp"

namespace moodcam {

Result<std::unique_ptr<LandmarkEstimator>> LandmarkEstimator::load(const nn::ModelFile &model, const nn::KernelSet &kernels)
{
	auto net = nn::LandmarkNetS8::load(model, kernels);
	if (!net)
		return net.status();
	auto e = std::make_unique<LandmarkEstimator>();
	e->net_ = std::move(*net);
	e->rgb_.resize(nn::kLandmarkInputValues);
	return e;
}

void landmarksFromOutput(const float *out, const FaceSquare &sq, Landmarks &landmarks) noexcept
{
	for (int i = 0; i < kNumLandmarks; ++i)
		landmarks[i] = { sq.x + out[2 * i] * sq.side, sq.y + out[2 * i + 1] * sq.side };
}

void LandmarkEstimator::estimate(const ImageView &frame, const FaceSquare &square, Landmarks &out) noexcept
{
	sampleSquare(frame, square, nn::kLandmarkInputSize, rgb_.data());
	normaliseForLandmarks(rgb_.data(), nn::kLandmarkInputValues, rgb_.data());
	net_->setInput(rgb_.data());
	float raw[nn::kLandmarkOutputs];
	net_->run(raw);
	landmarksFromOutput(raw, square, out);
}

} // namespace moodcam
