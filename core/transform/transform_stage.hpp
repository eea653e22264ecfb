// The pipeline's "transform" stage: the tracked expression mapped to the selected target,
// windowed and lip-corrected (Eq. 6), ramped when the target changes, scaled by the intensity.
#pragma once

#include "core/pipeline/stage.hpp"
#include "core/transform/expression_mapper.hpp"
#include "core/transform/temporal_transform.hpp"

#include <array>
#include <atomic>
#include <memory>

namespace moodcam::transform {

struct TransformStageSettings {
	TemporalSettings temporal;
	Expression source = Expression::Neutral; // the user's own expression domain
	// A user of the neutral domain who smiles is in happy's for as long as the smile lasts: from
	// a smile of `smileFrom` (the mean of the two shapes) the mapping starts to relay through
	// F_happy (the smile taken out), wholly so by `smileFull`. G, learnt from neutral faces, keeps
	// a smile it is given, so a smiling user asking for sad stayed smiling. -1: no smile shapes.
	std::array<int, 2> smileShapes { -1, -1 }; // mouthSmile_L, mouthSmile_R
	float smileFrom = 0.15f, smileFull = 0.35f;
	double transitionMs = 300.0; // a new target ramps in over this long
	// How far past the maps' change each target is taken, v* from v + intensity · gain · (G(v) − v)
	// with the weights' box widened to gain, and how far the target's own mouth opening at rest is
	// taken (openingGain). This face model's shapes at weight 1 are weaker than what a person shows
	// of sad and angry, and angry's snarl reads as a grin or disgust in a narrow opening, where a
	// shout reads angry. Chosen on real faces with tools/eval (docs/real_faces.md). By Expression,
	// each in 1..kMaxGain.
	std::array<float, kNumTargetExpressions> gain { 1.0f, 1.0f, 2.0f, 2.0f, 1.0f, 1.0f, 1.0f };
	std::array<float, kNumTargetExpressions> openingGain { 1.0f, 1.0f, 1.0f, 1.6f, 1.4f, 1.0f, 1.0f };
	// Shapes the gain leaves at the maps' change (squintShapes()).
	std::array<bool, fit::kNumExpressions> ungained {};
	// The target selected at run time (the buttons), read once per frame; null: the configured one.
	const std::atomic<Expression> *target = nullptr;
};

inline constexpr float kMaxGain = 3.0f;

// The squints (eyeSquint*, cheekSquint*), which the gain leaves alone: taken twice as far, angry's
// squint all but shut the eyes, and shut eyes over a wide mouth look like laughter.
std::array<bool, fit::kNumExpressions> squintShapes(const fit::FaceModel &model);

class TransformStage final : public Stage
{
public:
	TransformStage(std::unique_ptr<ExpressionMapper> mapper, const LipBasis &basis, const TransformStageSettings &settings);

	const char *name() const noexcept override { return "transform"; }
	Status configure(const PipelineSettings &settings) override;
	// Needs ctx.fit; writes ctx.transform (valid once the window has filled, delayFrames late).
	void process(FrameContext &ctx) noexcept override;
	// "transformed": frames with a v*; "unmapped": frames whose target has no trained mapping;
	// "relayed": frames mapped (in part) from a smile, through happy.
	int counters(StageCounter *out, int max) const noexcept override;

private:
	struct Pose {
		Eigen::Matrix3f rotation;
		Eigen::Vector3f translation;
		float focalPx;
	};
	void mapBlended(const ExpressionVector &v, ExpressionVector &mapped, float &confidence) noexcept;
	// The gain of the target being shown, ramped with it.
	float currentGain() const noexcept
	{
		const float from = settings_.gain[static_cast<int>(from_)], to = settings_.gain[static_cast<int>(to_)];
		return from + ramp_ * (to - from);
	}
	// source → target, relayed through happy by as much as v smiles (see smileShapes); relayed is
	// set when it was.
	bool mapFromUser(Expression target, const ExpressionVector &v, ExpressionVector &mapped, float &confidence, bool &relayed) noexcept;

	std::unique_ptr<ExpressionMapper> mapper_;
	LipBasis basis_;
	TransformStageSettings settings_;
	TemporalTransform temporal_;
	std::array<Eigen::Vector2f, kNumTargetExpressions> restOpening_ {}; // per target, cm (see configure())
	Expression configured_ = Expression::Neutral, from_ = Expression::Neutral, to_ = Expression::Neutral;
	float ramp_ = 1.0f, rampStep_ = 1.0f, intensity_ = 1.0f;
	std::array<Pose, kMaxWindowRadius + 1> poses_ {};
	std::int64_t frames_ = 0; // since the window was last reset
	std::atomic<std::int64_t> transformed_ { 0 }, unmapped_ { 0 }, relayed_ { 0 };
};

} // namespace moodcam::transform
