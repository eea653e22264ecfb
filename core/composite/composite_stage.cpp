// The composite stage: fail-safe, cross-fade, then the compositor.
#include "core/composite/composite_stage.hpp"

#include <algorithm>

namespace moodcam::composite {

CompositeStage::CompositeStage(const fit::FaceModel &model, std::unique_ptr<Compositor> compositor, const CompositeStageSettings &settings)
	: model_(model), compositor_(std::move(compositor)), settings_(settings)
{}

Status CompositeStage::configure(const PipelineSettings &settings)
{
	if (!compositor_)
		return internalError("composite stage without a compositor");
	if (!(settings_.fadeMs >= 0.0) || !(settings.fps > 0.0))
		return invalidArgument("composite: fade time must be >= 0 and the frame rate positive");
	if (!(settings_.minConfidence >= 0.0f && settings_.minConfidence <= 1.0f))
		return invalidArgument("composite: minimum confidence " + std::to_string(settings_.minConfidence) + " is outside 0..1");
	const CompositorSettings cs { settings.width, settings.height, settings_.levels };
	MOODCAM_TRY(builder_.configure(model_, cs));
	if (Status s = compositor_->configure(cs); !s)
		return s.withContext(std::string("compositor '") + compositor_->name() + "'");
	const double fadeFrames = settings_.fadeMs * settings.fps / 1000.0;
	fadeStep_ = fadeFrames > 1.0 ? static_cast<float>(1.0 / fadeFrames) : 1.0f;
	fade_ = 0.0f;
	heldConfidence_ = 0.0f;
	heldFace_ = false;
	heldLandmarks_ = {};
	lastAppearance_ = nullptr;
	composited_ = original_ = late_ = failed_ = 0;
	return Status::ok();
}

void CompositeStage::process(FrameContext &ctx) noexcept
{
	const float confidence = ctx.face.found ? ctx.face.confidence : 0.0f;
	const float heldConfidence = heldConfidence_;
	const bool heldFace = heldFace_;
	heldConfidence_ = confidence;
	heldFace_ = ctx.face.found;
	// The frame composited is the one before: its landmarks are the ones held until now.
	const Landmarks seen = heldLandmarks_;
	heldLandmarks_ = ctx.face.landmarks;
	if (ctx.appearance != lastAppearance_) {
		lastAppearance_ = ctx.appearance;
		++appearanceGeneration_;
	}
	ctx.effectApplied = false;
	Frame *out = ctx.delayed;
	if (!out)
		return;
	const transform::TransformResult &t = ctx.transform;
	const bool geometry = t.valid && t.delayFrames == delayFrames() && ctx.identity && ctx.appearance && ctx.appearance->valid;
	if (!geometry) {
		fade_ = 0.0f; // no face to fade: the frame is the original
		original_.fetch_add(1, std::memory_order_relaxed);
		const bool learnt = ctx.identity && ctx.appearance && ctx.appearance->valid;
		ctx.outputReason = !heldFace ? OutputReason::NoFace : !learnt ? OutputReason::Calibrating : OutputReason::NoFit;
		return;
	}
	if (settings_.skipAfterMs > 0.0 && static_cast<double>(ctx.elapsedNs) > settings_.skipAfterMs * 1e6) {
		late_.fetch_add(1, std::memory_order_relaxed);
		original_.fetch_add(1, std::memory_order_relaxed);
		ctx.outputReason = OutputReason::Late;
		return;
	}
	const bool passthrough = settings_.passthrough && settings_.passthrough->load(std::memory_order_relaxed);
	const bool wanted = !passthrough && heldConfidence >= settings_.minConfidence;
	fade_ = wanted ? fade_ + fadeStep_ : fade_ - fadeStep_;
	// Steps of 1/n do not add up to exactly 0 or 1 in floats.
	fade_ = fade_ < 0.5f * fadeStep_ ? 0.0f : fade_ > 1.0f - 0.5f * fadeStep_ ? 1.0f : fade_;
	ctx.outputReason = passthrough ? OutputReason::Passthrough : OutputReason::Doubted;
	if (fade_ <= 0.0f || !builder_.build(*ctx.identity, t, *ctx.appearance, appearanceGeneration_, fade_, layers_,
					     heldFace ? &seen : nullptr, ctx.neutralOffsets)) {
		if (fade_ > 0.0f)
			ctx.outputReason = OutputReason::Failed;
		original_.fetch_add(1, std::memory_order_relaxed);
		return;
	}
	if (!compositor_->compose(layers_, out->image)) {
		failed_.fetch_add(1, std::memory_order_relaxed);
		original_.fetch_add(1, std::memory_order_relaxed);
		ctx.outputReason = OutputReason::Failed;
		return;
	}
	ctx.effectApplied = true;
	ctx.outputReason = OutputReason::Composited;
	composited_.fetch_add(1, std::memory_order_relaxed);
}

int CompositeStage::counters(StageCounter *out, int max) const noexcept
{
	const StageCounter all[] = { { "composited", composited_.load(std::memory_order_relaxed) },
				     { "original", original_.load(std::memory_order_relaxed) },
				     { "late", late_.load(std::memory_order_relaxed) },
				     { "failed", failed_.load(std::memory_order_relaxed) } };
	const int n = std::min(max, 4);
	std::copy(all, all + n, out);
	return n;
}

} // namespace moodcam::composite
