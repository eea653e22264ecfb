// The landmarks stage.
#include "core/face/face_stage.hpp"

#include <cmath>

namespace moodcam {

FaceStage::FaceStage(std::unique_ptr<FaceDetector> detector, std::unique_ptr<LandmarkEstimator> estimator,
		     const FaceTrackerSettings &settings)
	: detector_(std::move(detector)), estimator_(std::move(estimator)), tracker_(*detector_, *estimator_, settings)
{}

Status FaceStage::configure(const PipelineSettings &settings)
{
	if (!(std::isfinite(settings.fps) && settings.fps > 0.0))
		return invalidArgument("landmarks: frame rate " + std::to_string(settings.fps) + " must be positive");
	frameNs_ = 1e9 / settings.fps;
	tracker_.reset();
	faces_ = 0;
	detectorRuns_ = 0;
	return {};
}

void FaceStage::process(FrameContext &ctx) noexcept
{
	if (!ctx.frame) {
		ctx.face = FaceResult {};
		return;
	}
	const auto t = static_cast<std::int64_t>(static_cast<double>(ctx.frame->sequence) * frameNs_);
	tracker_.process(ctx.frame->image, t, ctx.face);
	if (ctx.face.found)
		faces_.fetch_add(1, std::memory_order_relaxed);
	detectorRuns_.store(tracker_.detections(), std::memory_order_relaxed);
}

int FaceStage::counters(StageCounter *out, int max) const noexcept
{
	const StageCounter all[] = { { "faces", faces_.load(std::memory_order_relaxed) },
				     { "detector_runs", detectorRuns_.load(std::memory_order_relaxed) } };
	int n = 0;
	for (; n < max && n < 2; ++n)
		out[n] = all[n];
	return n;
}

} // namespace moodcam
