// The pipeline's "fit" stage: the 3D face fitted to each frame's landmarks, appearance once per person.
#pragma once

#include "core/fit/appearance.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/fit/posed_face.hpp"
#include "core/pipeline/stage.hpp"
#include "core/pipeline/worker.hpp"

#include <atomic>
#include <memory>
#include <optional>

namespace moodcam::fit {

// Camera frames mix the face with hair and background at the mesh's edge and the fitted normals
// are approximate: a firmer ridge on the lighting's shape than synthetic renders need.
inline AppearanceSettings cameraAppearanceSettings() noexcept
{
	AppearanceSettings s;
	s.lightingRegularisation = 1e-2f;
	return s;
}

struct FitStageSettings {
	FitSettings fit;
	AppearanceSettings appearance = cameraAppearanceSettings();
	int appearanceFrames = 3; // frames the appearance is estimated from, once the fit is calibrated
	int appearanceEvery = 5; // taken this many frames apart (different poses and expressions)
	double forgetAfterS = 2.0; // a face gone this long may be someone else: calibrate again
	// Where the appearance is solved (~100 ms at 1280x720): off the frame thread when given, so
	// the frames of a person being learnt are not held up; null: inline (tools and tests).
	Worker *worker = nullptr;
};

class FitStage final : public Stage
{
public:
	explicit FitStage(std::unique_ptr<FaceModel> model, const FitStageSettings &settings = {});
	~FitStage() override;

	const char *name() const noexcept override { return "fit"; }
	Status configure(const PipelineSettings &settings) override;
	// Fits ctx.face's landmarks into ctx.fit. While a person is new, the first frames also
	// estimate the identity and focal length (FitSettings::initFrames) and then the appearance
	// (appearanceFrames); that phase allocates, the steady state does not. With a worker the
	// appearance is solved there, and ctx.appearance stays null until it is done.
	void process(FrameContext &ctx) noexcept override;
	// "fits": frames fitted; "calibrations": people calibrated; "appearances": appearances estimated.
	int counters(StageCounter *out, int max) const noexcept override;

	const FaceModel &model() const noexcept { return *model_; }
	const FaceFitter &fitter() const noexcept { return fitter_; }
	const Appearance &appearance() const noexcept { return appearance_; }

private:
	void collectAppearance(FrameContext &ctx) noexcept;
	void takeSolved() noexcept; // the worker's appearance, once it has finished
	static void solveJob(void *stage) noexcept;

	std::unique_ptr<FaceModel> model_;
	FitStageSettings settings_;
	FaceFitter fitter_;
	PosedFace posed_;
	render::Rasterizer rasterizer_;
	render::GBuffer gbuffer_;
	AppearanceEstimator estimator_;
	Appearance appearance_;
	int width_ = 0, height_ = 0;
	int lostFrames_ = 0, forgetFrames_ = 60, sinceSample_ = 0;
	bool wasCalibrated_ = false;
	// The worker's solve: posted (solving_), then its result taken on the frame thread. A person
	// lost meanwhile (generation_ moved on) makes the result someone else's: dropped.
	bool solving_ = false;
	unsigned generation_ = 0, solvingGeneration_ = 0;
	std::optional<Appearance> solved_;
	std::atomic<std::int64_t> fits_ { 0 }, calibrations_ { 0 }, appearances_ { 0 };
};

} // namespace moodcam::fit
