// Training data for the expression models: a synthetic talking-face process and an importer for tracked clips.
//
// No openly licensed, emotion-labelled blendshape data set can be had, so the shipped expression
// models are trained on the process below (DESIGN.md, "Training data"). A sequence is one person
// talking for a few seconds in one emotional domain; every frame is a vector v [53] of ICT Face
// Model expression weights, 0 ≤ v_j ≤ 1, in model order. The process is head-independent: pose is
// the fitter's business, not the expression model's.
//
// v(t) = clamp₀¹( s(t) + b(t) + e(t) + r + n(t) + blink(t) + gaze(t) ), with eyeWide × (1 − blink):
//
// s(t) speech. A random phrase structure — phrases of 2..8 words, words of 1..3 syllables, a
//      syllable = [consonant] [consonant] vowel [consonant] — spelled as the 15 visemes of the
//      Oculus/MPEG-4 set (sil PP FF TH DD kk CH SS nn RR aa E I O U). Each viseme lasts 1/r s with r
//      drawn per viseme from visemesPerSecond (8..12 /s, so 4..5 syllables /s), with short pauses
//      between some words and 0.25..1.2 s of silence between phrases. A viseme is a target on a
//      few mouth and jaw shapes (jawOpen, mouthClose, mouthFunnel, mouthPucker, mouthLowerDown,
//      mouthUpperUp, mouthPress, mouthRollLower/Upper, mouthStretch, mouthShrugLower/Upper); one
//      stressed syllable per word opens 15..30 % wider. Coarticulation: every shape follows its
//      piecewise-constant target through a critically damped second-order system
//          x'' = ω² (g − x) − 2ω x'          (ω = jawOmega for the jaw, lipOmega for the lips)
//      solved exactly over each piece, so position and velocity are continuous, a short viseme is
//      undershot the way a real one is, and the signal is smooth at 30 fps. Per person the
//      articulation is scaled by one factor from articulationScale (0.6..1.3) and made up to 10 %
//      stronger on one side.
// b(t) brows with speech emphasis: 40 % of stressed syllables raise browInnerUp and browOuterUp by
//      up to browEmphasis, through the same follower with a slower ω (12 rad/s).
// e(t) emotion, zero for Neutral: the EMFACS prototype of the domain (Ekman & Friesen) translated to
//      ICT shapes through their FACS table, both sides of every sided shape —
//          happy     AU6+AU12              cheekSquint, mouthSmile
//          sad       AU1+AU4+AU15          browInnerUp, browDown, mouthFrown
//          surprised AU1+AU2+AU5+AU26      browInnerUp, browOuterUp, eyeWide, jawOpen
//          angry     AU4+AU5+AU7+AU23      browDown, eyeWide, eyeSquint, mouthPress
//          disgusted AU9+AU15+AU16         noseSneer, mouthFrown, mouthLowerDown
//          fearful   AU1+AU2+AU4+AU5+AU20+AU26
//                                          browInnerUp, browOuterUp, browDown, eyeWide, mouthStretch, jawOpen
//      (weights at full intensity: prototype()). Per sequence: an intensity I from `intensity`
//      (0.5..1), a gain of 0.85..1.15 per prototype shape, an asymmetry (the weaker side is
//      1 − |a| of the stronger, |a| ≤ maxAsymmetry = 0.35, either side; near symmetric, |a| ≤ 0.03,
//      in symmetricFraction of sequences), and an onset ramp (smoothstep from 0..30 % of I to I over
//      `onsetS`). The level then fluctuates slowly, I·(1 + f(t)) with f two sinusoids of 0.1..0.7 Hz
//      and peak |f| ≤ fluctuation; so the level stays above 0.4 after the onset and a simple
//      classifier can tell the domains apart, but it is never one constant point. Emotion adds to
//      speech (the jaw of surprise opens a talking jaw further) before the clamp.
// r    resting asymmetry, every domain: 2..4 shapes of a face at rest (one-sided smile, frown,
//      brow, squint, press, dimple) at up to restingAsymmetry each, fixed per person.
// n(t) Neutral only: every 1.5..6 s a tiny smile or frown (≤ neutralExpressionMax, with the resting
//      offset ≤ 0.15) that swells and fades over 0.6..2 s, so Neutral is a cloud and not a point;
//      one side weaker by up to neutralAsymmetry (0.5: the weaker keeps half; 1: one-sided).
// blink(t) eyeBlink_L and _R together, every blinkIntervalS (2..6 s), lasting blinkDurationS
//      (≈150 ms: a faster close, a slower open), 85..100 % closed.
// gaze(t) fixations of 0.3..2 s joined by saccades (follower with ω = 40 rad/s) over eyeLookIn,
//      Out, Up and Down, at most gazeAmplitude (0 matches a fitter that holds gaze at zero).
//
// Determinism: each part draws from its own std::mt19937_64 seeded by a fixed SplitMix64 mix of
// (seed, domain, part), and turns raw 64-bit outputs into numbers itself rather than through the
// standard library's distributions, whose algorithms differ between library versions. So a
// sequence depends on (domain, frames, seed) only, not on call order, and a longer sequence
// begins with the frames of a shorter one.
#pragma once

#include "core/base/expression.hpp"
#include "core/base/status.hpp"
#include "core/fit/face_model.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace moodcam::train {

using ExpressionVector = Eigen::Matrix<float, fit::kNumExpressions, 1>;

// The ICT Face Model's 53 expression shapes (ARKit names) in model order: the column names
// moodcam-track writes and the order of ExpressionVector.
const std::array<std::string, fit::kNumExpressions> &ictShapeNames();

// What target t shows at least at intensity 1 (the maps' "<t>.floor", v* = max(G(v), floor)):
// the action units by which an independent expression classifier, and a person, tell the target
// on real faces. Zero for neutral and for a target without one.
ExpressionVector visibleTargetFloor(Expression t);

struct ExpressionSequence {
	Expression domain = Expression::Neutral;
	float fps = 30.0f;
	std::vector<ExpressionVector> frames;
	std::string source; // "synthetic happy seed 12" or "clip.csv:rows 2-151" (file lines)
};

// A closed interval a value is drawn from uniformly.
struct SynthRange {
	float min = 0.0f;
	float max = 0.0f;
};

struct SynthSettings {
	float fps = 30.0f;

	// Speech
	SynthRange visemesPerSecond { 8.0f, 12.0f };
	int minWordsPerPhrase = 2;
	int maxWordsPerPhrase = 8;
	SynthRange phrasePauseS { 0.25f, 1.2f };
	SynthRange articulationScale { 0.6f, 1.3f }; // per person, on every viseme target
	float jawOmega = 24.0f; // rad/s; the jaw is heavier than the lips
	float lipOmega = 34.0f; // rad/s
	float browEmphasis = 0.2f; // brow raise on an emphasised syllable

	// Eyes
	SynthRange blinkIntervalS { 2.0f, 6.0f };
	SynthRange blinkDurationS { 0.12f, 0.2f };
	float gazeAmplitude = 0.2f; // largest eyeLook* weight

	// Emotion (non-neutral domains)
	SynthRange intensity { 0.5f, 1.0f };
	float maxAsymmetry = 0.35f; // the weaker side is at least 1 − this of the stronger
	float symmetricFraction = 0.25f; // sequences with |asymmetry| ≤ 0.03
	SynthRange onsetS { 0.2f, 0.8f };
	float fluctuation = 0.15f; // peak relative change of the level over time

	// Person and Neutral
	float restingAsymmetry = 0.05f; // largest resting offset of one shape
	float neutralExpressionMax = 0.1f; // largest tiny smile or frown of Neutral
	float neutralAsymmetry = 0.5f; // largest |a| of one: its weaker side keeps 1 − |a| of the stronger
};

class ExpressionSynth
{
public:
	// Looks every shape the process uses up by name; an unknown or missing name is an error naming
	// it, and so is a setting out of its range.
	static Result<ExpressionSynth> create(const std::array<std::string, fit::kNumExpressions> &shapeNames,
					      const SynthSettings &settings = {});

	// One person talking for `frames` frames with `domain`'s emotion; deterministic for
	// (domain, frames, seed), independent of call order.
	ExpressionSequence generate(Expression domain, int frames, std::uint64_t seed) const;
	// The emotion's prototype at full intensity, both sides equal (zeros for Neutral).
	ExpressionVector prototype(Expression domain) const;
	// Whether the process models this domain: all seven.
	static bool supports(Expression domain) noexcept;

	const SynthSettings &settings() const noexcept { return settings_; }

private:
	enum class Side : std::uint8_t {
		Centre,
		Left,
		Right,
	};
	struct Term {
		int shape = 0;
		float weight = 0.0f;
		Side side = Side::Centre;
	};
	// One shape the speech follower drives.
	struct Channel {
		int shape = 0;
		float omega = 0.0f;
		Side side = Side::Centre;
	};

	ExpressionSynth() = default;

	SynthSettings settings_;
	std::vector<Channel> speechChannels_;
	std::vector<std::vector<float>> visemeTargets_; // [viseme][channel]
	std::array<std::vector<Term>, kNumTargetExpressions> prototypes_;
	std::vector<Term> browEmphasis_, resting_, smile_, frown_;
	int blink_[2] = {}, eyeWide_[2] = {};
	int lookIn_[2] = {}, lookOut_[2] = {}, lookUp_[2] = {}, lookDown_[2] = {};
};

// All frames of the sequences as columns, [53 × N].
Eigen::MatrixXf stackFrames(const std::vector<ExpressionSequence> &sequences);

// Reads a moodcam-track CSV (header: time_s,face,yaw_deg,pitch_deg,roll_deg,tx_cm,ty_cm,tz_cm,
// focal_px,<53 shape names>,reprojection_px) labelled by the caller with `domain`. Rows with
// face = 1 are kept; each run of consecutive face rows becomes one sequence, at the frame rate of
// time_s (30 fps without it). Columns are found by name, in any order; every one of the 53 names
// and `face` must be there. A bad file is an error naming the file, the line and the problem:
// a missing column, a row with the wrong number of fields, a non-number, a weight outside [0, 1]
// by more than 1e-3 (within that it is clamped), no face rows.
Result<std::vector<ExpressionSequence>> readTrackCsv(const std::string &path, Expression domain);
// The same for a model whose shapes have these names, in this order.
Result<std::vector<ExpressionSequence>> readTrackCsv(const std::string &path, Expression domain,
						     const std::array<std::string, fit::kNumExpressions> &shapeNames);

} // namespace moodcam::train
