// The pipeline's "landmarks" stage: the face tracker on every frame, its result in the context.
#pragma once

#include "core/face/face_tracker.hpp"
#include "core/pipeline/stage.hpp"

#include <atomic>
#include <memory>

namespace moodcam {

class FaceStage final : public Stage
{
public:
	// Owns the detector and the estimator it tracks with.
	FaceStage(std::unique_ptr<FaceDetector> detector, std::unique_ptr<LandmarkEstimator> estimator,
		  const FaceTrackerSettings &settings = {});

	const char *name() const noexcept override { return "landmarks"; }
	Status configure(const PipelineSettings &settings) override;
	// Time for the smoothing comes from the frame's sequence number and the stream's frame
	// rate, so a file processed faster than real time is smoothed as it will be watched.
	void process(FrameContext &ctx) noexcept override;
	// "faces": frames with a face; "detector_runs": full-frame searches (reacquisitions).
	int counters(StageCounter *out, int max) const noexcept override;

private:
	std::unique_ptr<FaceDetector> detector_;
	std::unique_ptr<LandmarkEstimator> estimator_;
	FaceTracker tracker_;
	double frameNs_ = 1e9 / 30.0;
	std::atomic<std::int64_t> faces_ { 0 };
	std::atomic<std::int64_t> detectorRuns_ { 0 };
};

} // namespace moodcam
