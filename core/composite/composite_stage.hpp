// The pipeline's "composite" stage: the face re-rendered with v* and blended into the frame it
// belongs to (one frame back), or — when anything is missing or late — that frame unchanged.
#pragma once

#include "core/composite/compositor.hpp"
#include "core/composite/face_layers.hpp"
#include "core/pipeline/stage.hpp"

#include <atomic>
#include <memory>

namespace moodcam::composite {

struct CompositeStageSettings {
	int levels = 5; // Laplacian pyramid levels
	double fadeMs = 300.0; // switching the effect on or off cross-fades over this long
	// A face the tracker is less sure of than this fades back to the original.
	float minConfidence = 0.5f;
	// When the stages before this one took longer than this (live inputs: the frame would be
	// late), the frame goes out unchanged. 0: never.
	double skipAfterMs = 0.0;
	// The buttons' passthrough switch, read per frame; null: never.
	const std::atomic<bool> *passthrough = nullptr;
};

class CompositeStage final : public Stage
{
public:
	// The model must outlive the stage (the fit stage owns it).
	CompositeStage(const fit::FaceModel &model, std::unique_ptr<Compositor> compositor, const CompositeStageSettings &settings);

	const char *name() const noexcept override { return "composite"; }
	// The frame composited is the one before the current: the transform's v* comes one late.
	int delayFrames() const noexcept override { return 1; }
	Status configure(const PipelineSettings &settings) override;
	// Composites ctx.transform into ctx.delayed (the frame it belongs to) and sets
	// ctx.effectApplied. The effect fades in when a face is (again) there and fades out on
	// passthrough or low confidence; without a fit (no face) the frame goes out as it came.
	void process(FrameContext &ctx) noexcept override;
	// "composited": frames that went out changed; "original": went out unchanged;
	// "late": unchanged because the frame was late; "failed": the compositor refused.
	int counters(StageCounter *out, int max) const noexcept override;

	const Compositor &compositor() const noexcept { return *compositor_; }
	float fade() const noexcept { return fade_; }

private:
	const fit::FaceModel &model_;
	std::unique_ptr<Compositor> compositor_;
	CompositeStageSettings settings_;
	FaceLayerBuilder builder_;
	FaceLayers layers_;
	float fade_ = 0.0f, fadeStep_ = 1.0f;
	float heldConfidence_ = 0.0f; // the delayed frame's face confidence
	bool heldFace_ = false; // and whether it had a face
	Landmarks heldLandmarks_ {}; // and its landmarks
	const fit::Appearance *lastAppearance_ = nullptr;
	unsigned appearanceGeneration_ = 0;
	std::atomic<std::int64_t> composited_ { 0 }, original_ { 0 }, late_ { 0 }, failed_ { 0 };
};

} // namespace moodcam::composite
