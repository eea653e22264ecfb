// Windowed, lip-corrected target expression (paper §5, Eq. 6):
//
//   v*_t = argmin ‖v* − Σ_j w_j v_g,j / Σ_j w_j‖² + α ‖B v* − m‖²   s.t. 0 ≤ v* ≤ 1,  j = t−k … t+k
//
//   v_g,j [53]  the mapped expression of frame j, w_j its discriminator confidence D(v_g,j)
//   B [2 × 53]  the mouth's openings in the expression basis (cm per unit weight): the inner lips'
//               (key vertex 62 above 66) and the outer lips' (51 above 57), both vertical
//   m [2]       the tracked openings, B v_t (the identity and neutral shape are common to both
//               faces, so only the expression part differs), α = 1000 cm⁻²
// The paper holds the 4 key lip vertices in place, all 3 coordinates. Where a target moves them —
// a smile draws the lips up and back, a frown down — that took the target away: happy was the
// upstream classifier's top class on no frame of a real neutral face (0 of 25), and on 96 % with
// the lip term off. What speech needs of the lips is how far they open; the rest may move.
//
// plus β ‖(v* − ṽ) − c_{t−1}‖², c_{t−1} = v*_{t−1} − ṽ_{t−1} the previous frame's correction (not in
// the paper; TemporalSettings::correctionSmoothing). A target may open the mouth wider than the user
// holds it (surprise): m = B v_t + o, o ≥ 0 the target's own opening at rest (TransformStage), so
// speech still moves the lips by what it moves them. As a box QP ½ xᵀHx − gᵀx:
// H = (1 + β) I + α BᵀB, g = (1 + β) ṽ + β c_{t−1} + α BᵀB v_t, solved by projected Newton
// (core/fit/box_qp.hpp), in double. Frame t's v* needs frame t+k: the output is k frames late.
#pragma once

#include "core/fit/box_qp.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/fit/face_model.hpp"

#include <array>
#include <initializer_list>

namespace moodcam::transform {

using fit::ExpressionVector;
inline constexpr int kLipRows = 3 * fit::kNumKeyLipVertices;
inline constexpr int kMaxWindowRadius = 3;
inline constexpr int kMaxQpIterations = 60;
using LipBasis = Eigen::Matrix<float, kLipRows, fit::kNumExpressions>;

// B: rows 3i..3i+2 = the expression deltas at key lip vertex i.
LipBasis lipBasis(const fit::FaceModel &model) noexcept;

struct TemporalSettings {
	int windowRadius = 1; // k
	float lipWeight = 1000.0f; // α; 0 turns the lip term off
	// Shapes that follow the source instead of the mapping (pinned to v_t): the eyes' own
	// movements, which an expression does not change (eyeMovementShapes()).
	std::array<bool, fit::kNumExpressions> followSource {};
	// β of the term β‖(v* − ṽ) − c_{t−1}‖²: the lip correction c = v* − ṽ changes smoothly from
	// frame to frame, so the QP does not hop between shape mixes that give the same lips (the box
	// makes it choose a different mix as the mapped face moves). The lips stay on the tracked ones
	// (α ≫ β). 0 turns it off. 10: the output's jitter falls below the source's for every target
	// (expression_mapping_acceptance_test).
	float correctionSmoothing = 10.0f;
};

// Which shapes TemporalSettings::followSource should pin for this model: gaze (eyeLook*), which
// the landmarks do not see, and blinks (eyeBlink*), which are the user's own: a blink in the call
// stays a blink, and no mapping closes the eyes by itself.
std::array<bool, fit::kNumExpressions> eyeMovementShapes(const fit::FaceModel &model);
// The model's shapes whose names start with one of prefixes.
std::array<bool, fit::kNumExpressions> shapesStartingWith(const fit::FaceModel &model, std::initializer_list<const char *> prefixes);

class TemporalTransform
{
public:
	// Checks the settings (k in 0..kMaxWindowRadius, α ≥ 0, B finite).
	Status configure(const LipBasis &basis, const TemporalSettings &settings);
	void reset() noexcept
	{
		count_ = 0;
		correction_.setZero();
	}
	int delayFrames() const noexcept { return settings_.windowRadius; }

	// Adds frame t: its tracked v, mapped v_g and confidence w. Once k more frames have come,
	// writes v* of frame t − k into out (and that frame's tracked v into source) and returns true.
	// opening: o of that frame (cm, inner and outer; zero keeps the user's openings). upper: the
	// box's upper bound for that frame's weights (at least 1; a target taken past the maps' change
	// needs more, TransformStageSettings::gain).
	bool push(const ExpressionVector &tracked, const ExpressionVector &mapped, float confidence, ExpressionVector &out,
		  ExpressionVector &source, const Eigen::Vector2f &opening = Eigen::Vector2f::Zero(), float upper = 1.0f) noexcept;
	// The QP alone for one frame: blended target ṽ, tracked v → v*. Warm-starts from out.
	// previousCorrection: c_{t−1} of the smoothing term (zero for a first frame).
	fit::BoxQpResult solve(const ExpressionVector &blended, const ExpressionVector &tracked, const ExpressionVector &previousCorrection,
			       ExpressionVector &out, const Eigen::Vector2f &opening = Eigen::Vector2f::Zero(),
			       float upper = 1.0f) const noexcept;
	// B v: the inner and outer openings of v (cm, from the neutral's).
	Eigen::Vector2f openings(const ExpressionVector &v) const noexcept { return openings_ * v; }

	// ‖B (a − b)‖ per key lip vertex, cm: how far the lips of a are from those of b.
	std::array<float, fit::kNumKeyLipVertices> lipDistance(const ExpressionVector &a, const ExpressionVector &b) const noexcept;
	// The inner and outer openings of a minus those of b, cm (what the lip term holds).
	std::array<float, 2> openingDifference(const ExpressionVector &a, const ExpressionVector &b) const noexcept;

private:
	struct Entry {
		ExpressionVector tracked, mapped;
		float weight = 0.0f;
		Eigen::Vector2f opening = Eigen::Vector2f::Zero();
		float upper = 1.0f;
	};
	// In double: α = 1000 makes H stiff enough that float rounding stalls the last Newton steps.
	using Mat = Eigen::Matrix<double, fit::kNumExpressions, fit::kNumExpressions>;
	TemporalSettings settings_;
	LipBasis basis_ = LipBasis::Zero();
	// The openings' rows, B of the QP (see the top of this file).
	Eigen::Matrix<float, 2, fit::kNumExpressions> openings_ = Eigen::Matrix<float, 2, fit::kNumExpressions>::Zero();
	Mat h_ = Mat::Identity(), btb_ = Mat::Zero();
	std::array<Entry, 2 * kMaxWindowRadius + 1> ring_ {};
	int count_ = 0; // frames pushed since reset
	ExpressionVector last_ = ExpressionVector::Zero(); // warm start
	ExpressionVector correction_ = ExpressionVector::Zero(); // c_{t−1} = v*_{t−1} − ṽ_{t−1}
};

} // namespace moodcam::transform
