// Per frame: map (both ends of a ramp), blend by intensity, window + lip QP, hand on with the pose.
#include "core/transform/transform_stage.hpp"

#include <algorithm>

namespace moodcam::transform {

std::array<bool, fit::kNumExpressions> squintShapes(const fit::FaceModel &model)
{
	return shapesStartingWith(model, { "eyeSquint", "cheekSquint" });
}

TransformStage::TransformStage(std::unique_ptr<ExpressionMapper> mapper, const LipBasis &basis, const TransformStageSettings &settings)
	: mapper_(std::move(mapper)), basis_(basis), settings_(settings)
{}

Status TransformStage::configure(const PipelineSettings &settings)
{
	if (!mapper_)
		return internalError("transform stage without an expression mapping");
	if (Status s = temporal_.configure(basis_, settings_.temporal); !s)
		return s;
	if (!(settings.intensity >= 0.0f && settings.intensity <= 1.0f))
		return invalidArgument("transform intensity " + std::to_string(settings.intensity) + " is outside 0..1");
	for (int e = 0; e < kNumTargetExpressions; ++e)
		for (const auto &[what, gain] :
		     { std::pair { "gain", settings_.gain[e] }, std::pair { "opening gain", settings_.openingGain[e] } })
			if (!(gain >= 1.0f && gain <= kMaxGain))
				return invalidArgument(std::string("transform ") + what + " for '" +
						       expressionName(static_cast<Expression>(e)) + "' is " + std::to_string(gain) +
						       ", outside 1.." + std::to_string(kMaxGain));
	if (!(settings_.transitionMs >= 0.0) || settings.fps <= 0.0)
		return invalidArgument("transform transition time must be >= 0 and the frame rate positive");
	if (!mapper_->has(settings_.source))
		return invalidArgument(std::string("transform source expression '") + expressionName(settings_.source) +
				       "' has no trained mapping");
	// A target chosen at start that the maps do not hold would leave every frame unmapped.
	if (!mapper_->has(settings.target))
		return invalidArgument(std::string("expression '") + expressionName(settings.target) +
				       "': the expression maps have no mapping for it; they map " + mapper_->targetList());
	intensity_ = settings.intensity;
	const double rampFrames = settings_.transitionMs * settings.fps / 1000.0;
	rampStep_ = rampFrames > 1.0 ? static_cast<float>(1.0 / rampFrames) : 1.0f;
	configured_ = from_ = to_ = settings.target;
	// Each target's own mouth opening at rest, where it opens the mouth: the lip term lets the
	// target open it by that much (surprise drops the jaw) and speech move it as it does.
	for (int e = 0; e < kNumTargetExpressions; ++e) {
		ExpressionVector rest;
		float c = 0.0f;
		const Expression target = static_cast<Expression>(e);
		restOpening_[e].setZero();
		if (mapper_->map(settings_.source, target, ExpressionVector::Zero(), rest, c))
			restOpening_[e] = settings_.openingGain[e] * temporal_.openings(rest).cwiseMax(0.0f);
	}
	ramp_ = 1.0f;
	frames_ = 0;
	return Status::ok();
}

bool TransformStage::mapFromUser(Expression target, const ExpressionVector &v, ExpressionVector &mapped, float &confidence,
				 bool &relayed) noexcept
{
	const bool ok = mapper_->map(settings_.source, target, v, mapped, confidence);
	const auto [left, right] = settings_.smileShapes;
	if (!ok || settings_.source != Expression::Neutral || target == Expression::Happy || left < 0 || right < 0 ||
	    !mapper_->has(Expression::Happy))
		return ok;
	const float smile = 0.5f * (v(left) + v(right));
	const float w = std::clamp((smile - settings_.smileFrom) / (settings_.smileFull - settings_.smileFrom), 0.0f, 1.0f);
	if (w <= 0.0f)
		return ok;
	ExpressionVector fromHappy;
	float relayedConfidence = 0.0f;
	if (!mapper_->map(Expression::Happy, target, v, fromHappy, relayedConfidence))
		return ok;
	mapped += w * (fromHappy - mapped);
	confidence += w * (relayedConfidence - confidence);
	relayed = true;
	return ok;
}

void TransformStage::mapBlended(const ExpressionVector &v, ExpressionVector &mapped, float &confidence) noexcept
{
	bool relayed = false;
	bool ok = mapFromUser(to_, v, mapped, confidence, relayed);
	if (ramp_ < 1.0f) {
		ExpressionVector before;
		float beforeConfidence = 0.0f;
		ok = mapFromUser(from_, v, before, beforeConfidence, relayed) && ok;
		mapped = before + ramp_ * (mapped - before);
		confidence = beforeConfidence + ramp_ * (confidence - beforeConfidence);
	}
	if (!ok)
		unmapped_.fetch_add(1, std::memory_order_relaxed);
	if (relayed)
		relayed_.fetch_add(1, std::memory_order_relaxed);
	// Intensity 0 keeps the user's own expression, 1 the full mapping, taken past by the gain.
	const ExpressionVector change = intensity_ * (mapped - v);
	const float further = currentGain() - 1.0f;
	mapped = v + change;
	for (int j = 0; j < fit::kNumExpressions; ++j)
		if (!settings_.ungained[j])
			mapped(j) += further * change(j);
}

void TransformStage::process(FrameContext &ctx) noexcept
{
	ctx.transform = TransformResult {};
	const Expression wanted = settings_.target ? settings_.target->load(std::memory_order_relaxed) : configured_;
	if (wanted != to_) {
		// A target chosen mid-ramp starts from the one that was nearly there.
		from_ = ramp_ >= 0.5f ? to_ : from_;
		to_ = wanted;
		ramp_ = 0.0f;
	}
	ramp_ = std::min(1.0f, ramp_ + rampStep_);
	if (!ctx.fit.valid) {
		temporal_.reset();
		frames_ = 0;
		return;
	}
	ExpressionVector mapped;
	float confidence = 0.0f;
	mapBlended(ctx.fit.expression, mapped, confidence);
	const int k = temporal_.delayFrames();
	poses_[frames_ % (k + 1)] = { ctx.fit.rotation, ctx.fit.translation, ctx.fit.focalPx };
	++frames_;
	TransformResult &r = ctx.transform;
	const Eigen::Vector2f &before = restOpening_[static_cast<int>(from_)], &after = restOpening_[static_cast<int>(to_)];
	const Eigen::Vector2f opening = intensity_ * (before + ramp_ * (after - before));
	if (!temporal_.push(ctx.fit.expression, mapped, confidence, r.expression, r.source, opening, currentGain()))
		return;
	// The frame k back sits k slots before this one in a ring of k + 1: the slot written next.
	const Pose &p = poses_[frames_ % (k + 1)];
	r.valid = true;
	r.delayFrames = k;
	r.target = to_;
	r.ramp = ramp_;
	r.confidence = confidence;
	r.rotation = p.rotation;
	r.translation = p.translation;
	r.focalPx = p.focalPx;
	transformed_.fetch_add(1, std::memory_order_relaxed);
}

int TransformStage::counters(StageCounter *out, int max) const noexcept
{
	const StageCounter all[] = { { "transformed", transformed_.load(std::memory_order_relaxed) },
				     { "unmapped", unmapped_.load(std::memory_order_relaxed) },
				     { "relayed", relayed_.load(std::memory_order_relaxed) } };
	const int n = std::min(max, 3);
	std::copy(all, all + n, out);
	return n;
}

} // namespace moodcam::transform
