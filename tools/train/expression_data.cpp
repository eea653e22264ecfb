// The synthetic talking-face expression process and the moodcam-track CSV importer.
#include "tools/train/expression_data.hpp"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>
#include <string_view>

namespace moodcam::train {

namespace {

using fit::kNumExpressions;

// ---- Names --------------------------------------------------------------------------------------

// A shape and its weight; a name ending in "_*" stands for both its _L and _R shapes.
struct NamedTerm {
	const char *name;
	float weight;
};

enum Viseme : int {
	kSil,
	kPP, // p b m
	kFF, // f v
	kTH, // th
	kDD, // t d l
	kKK, // k g
	kCH, // ch j sh
	kSS, // s z
	kNN, // n ng
	kRR, // r
	kAA, // a
	kE, // e
	kI, // i
	kO, // o
	kU, // u
	kNumVisemes,
};

// Viseme targets, before the person's articulation scale and the syllable's stress. Jaw openings
// follow the usual ordering of speech (aa > O > E > kk > I, DD > ... > PP); rounding vowels and
// postalveolars funnel and pucker; spread vowels and sibilants stretch; bilabials press and roll.
const std::vector<NamedTerm> kVisemeTerms[kNumVisemes] = {
	/* sil */ {},
	/* PP  */
	{ { "jawOpen", 0.08f },
	  { "mouthClose", 0.08f },
	  { "mouthPress_*", 0.35f },
	  { "mouthRollLower", 0.15f },
	  { "mouthRollUpper", 0.1f },
	  { "mouthShrugLower", 0.15f } },
	/* FF  */ { { "jawOpen", 0.1f }, { "mouthRollLower", 0.4f }, { "mouthUpperUp_*", 0.2f }, { "mouthShrugUpper", 0.1f } },
	/* TH  */ { { "jawOpen", 0.15f }, { "mouthLowerDown_*", 0.1f }, { "mouthUpperUp_*", 0.05f } },
	/* DD  */ { { "jawOpen", 0.2f }, { "mouthLowerDown_*", 0.15f }, { "mouthStretch_*", 0.08f } },
	/* kk  */ { { "jawOpen", 0.25f }, { "mouthLowerDown_*", 0.1f }, { "mouthStretch_*", 0.1f } },
	/* CH  */
	{ { "jawOpen", 0.12f },
	  { "mouthFunnel", 0.45f },
	  { "mouthPucker", 0.2f },
	  { "mouthUpperUp_*", 0.15f },
	  { "mouthLowerDown_*", 0.15f } },
	/* SS  */ { { "jawOpen", 0.06f }, { "mouthStretch_*", 0.2f }, { "mouthUpperUp_*", 0.1f }, { "mouthLowerDown_*", 0.1f } },
	/* nn  */ { { "jawOpen", 0.15f }, { "mouthLowerDown_*", 0.08f } },
	/* RR  */ { { "jawOpen", 0.15f }, { "mouthFunnel", 0.3f }, { "mouthPucker", 0.25f } },
	/* aa  */ { { "jawOpen", 0.55f }, { "mouthLowerDown_*", 0.3f }, { "mouthUpperUp_*", 0.1f }, { "mouthStretch_*", 0.08f } },
	/* E   */ { { "jawOpen", 0.35f }, { "mouthStretch_*", 0.25f }, { "mouthLowerDown_*", 0.25f }, { "mouthUpperUp_*", 0.15f } },
	/* I   */ { { "jawOpen", 0.2f }, { "mouthStretch_*", 0.3f }, { "mouthUpperUp_*", 0.15f }, { "mouthLowerDown_*", 0.15f } },
	/* O   */ { { "jawOpen", 0.4f }, { "mouthFunnel", 0.5f }, { "mouthPucker", 0.3f } },
	/* U   */ { { "jawOpen", 0.15f }, { "mouthPucker", 0.65f }, { "mouthFunnel", 0.3f } },
};

// Rough English frequencies of the consonant and vowel classes, so that alveolars dominate.
constexpr Viseme kConsonants[] = { kPP, kFF, kTH, kDD, kKK, kCH, kSS, kNN, kRR };
constexpr double kConsonantOdds[] = { 0.12, 0.08, 0.06, 0.22, 0.12, 0.05, 0.15, 0.12, 0.08 };
constexpr Viseme kVowels[] = { kAA, kE, kI, kO, kU };
constexpr double kVowelOdds[] = { 0.25, 0.25, 0.25, 0.13, 0.12 };
constexpr double kSyllableOdds[] = { 0.45, 0.35, 0.2 }; // 1, 2 or 3 syllables a word

// EMFACS prototypes at full intensity, in Expression order (Neutral has none).
const std::vector<NamedTerm> kPrototypeTerms[kNumTargetExpressions] = {
	/* neutral   */ {},
	/* happy     AU6+AU12 */ { { "cheekSquint_*", 0.8f }, { "mouthSmile_*", 0.9f } },
	/* sad       AU1+AU4+AU15 */ { { "browInnerUp_*", 0.8f }, { "browDown_*", 0.4f }, { "mouthFrown_*", 0.8f } },
	/* angry     AU4+AU5+AU7+AU23 */
	{ { "browDown_*", 0.85f }, { "eyeWide_*", 0.4f }, { "eyeSquint_*", 0.5f }, { "mouthPress_*", 0.7f } },
	/* surprised AU1+AU2+AU5+AU26 */
	{ { "browInnerUp_*", 0.85f }, { "browOuterUp_*", 0.85f }, { "eyeWide_*", 0.8f }, { "jawOpen", 0.45f } },
	/* disgusted AU9+AU15+AU16 */ { { "noseSneer_*", 0.85f }, { "mouthFrown_*", 0.5f }, { "mouthLowerDown_*", 0.5f } },
	/* fearful   AU1+AU2+AU4+AU5+AU20+AU26 */
	{ { "browInnerUp_*", 0.8f },
	  { "browOuterUp_*", 0.5f },
	  { "browDown_*", 0.45f },
	  { "eyeWide_*", 0.85f },
	  { "mouthStretch_*", 0.65f },
	  { "jawOpen", 0.3f } },
};

// The least each target shows, in Expression order. Chosen on real neutral faces with the
// yardstick (tools/eval, docs/real_faces.md): the EMFACS prototypes above, as the generators
// learnt them, were too faint to be told. Angry closed-lipped (AU4+AU7+AU23) read as neutral at
// any weight; the classifier, as people do, reads anger in lowered brows with a snarl that bares
// the teeth (AU4+AU9+AU10+AU15+AU25). Surprise needs the jaw dropped well open (AU26/27).
const std::vector<NamedTerm> kVisibleTerms[kNumTargetExpressions] = {
	/* neutral   */ {},
	/* happy     */ {},
	/* sad       AU1+AU15 */ { { "browInnerUp_*", 1.0f }, { "mouthFrown_*", 1.0f } },
	/* angry     AU4+AU9+AU10+AU15+AU25 */
	{ { "browDown_*", 1.0f }, { "noseSneer_*", 0.7f }, { "mouthUpperUp_*", 0.7f }, { "mouthFrown_*", 0.6f }, { "jawOpen", 0.4f } },
	/* surprised AU1+AU2+AU5+AU27 */
	{ { "browInnerUp_*", 1.0f }, { "browOuterUp_*", 1.0f }, { "eyeWide_*", 1.0f }, { "jawOpen", 0.7f } },
	/* disgusted */ {},
	/* fearful   */ {},
};

const std::vector<NamedTerm> kBrowEmphasisTerms = { { "browInnerUp_*", 1.0f }, { "browOuterUp_*", 0.7f } };
// One-sided shapes a face can hold at rest; each is listed per side so that a pick is one-sided.
const std::vector<NamedTerm> kRestingTerms = {
	{ "mouthSmile_L", 1.0f }, { "mouthSmile_R", 1.0f },  { "mouthFrown_L", 1.0f },	{ "mouthFrown_R", 1.0f },  { "browDown_L", 1.0f },
	{ "browDown_R", 1.0f },	  { "browInnerUp_L", 1.0f }, { "browInnerUp_R", 1.0f }, { "eyeSquint_L", 1.0f },   { "eyeSquint_R", 1.0f },
	{ "mouthPress_L", 1.0f }, { "mouthPress_R", 1.0f },  { "mouthDimple_L", 1.0f }, { "mouthDimple_R", 1.0f },
};
const std::vector<NamedTerm> kSmileTerms = { { "mouthSmile_*", 1.0f }, { "cheekSquint_*", 0.3f } };
const std::vector<NamedTerm> kFrownTerms = { { "mouthFrown_*", 1.0f }, { "browDown_*", 0.3f } };

constexpr float kBrowOmega = 12.0f; // rad/s: brows move slower than lips
constexpr float kGazeOmega = 40.0f; // rad/s: a saccade takes some 50 ms
constexpr double kBlinkCloseFraction = 0.35; // a blink closes faster than it opens

// ---- Random numbers -----------------------------------------------------------------------------

// The parts of the process, each with its own random stream so that changing one leaves the others.
enum Part : std::uint64_t {
	kPerson = 1,
	kSpeech,
	kBlink,
	kGaze,
	kEmotion,
	kNeutral,
};

// SplitMix64 (Steele, Lea & Flood 2014): a bijective mix, so nearby seeds give unrelated streams.
std::uint64_t splitMix64(std::uint64_t z)
{
	z += 0x9e3779b97f4a7c15ull;
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

std::uint64_t streamSeed(std::uint64_t seed, Expression domain, Part part)
{
	return splitMix64(splitMix64(splitMix64(seed) ^ (static_cast<std::uint64_t>(domain) + 1)) ^ part);
}

// Numbers made from the raw engine output, so that a seed gives the same data with any standard
// library (the algorithms of std::uniform_real_distribution and friends are unspecified).
class Random
{
public:
	explicit Random(std::uint64_t seed) : engine_(seed) {}

	double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; } // [0, 1)
	double uniform(double a, double b) { return a + (b - a) * uniform(); }
	double uniform(const SynthRange &r) { return uniform(r.min, r.max); }
	bool chance(double p) { return uniform() < p; }
	int integer(int lo, int hi) { return lo + std::min(hi - lo, static_cast<int>(uniform() * (hi - lo + 1))); }
	// An index drawn with the given (positive, not necessarily normalised) odds.
	template <std::size_t N> int pick(const double (&odds)[N])
	{
		double total = 0.0;
		for (double o : odds)
			total += o;
		double u = uniform() * total;
		for (std::size_t i = 0; i + 1 < N; ++i) {
			if (u < odds[i])
				return static_cast<int>(i);
			u -= odds[i];
		}
		return static_cast<int>(N - 1);
	}

private:
	std::mt19937_64 engine_;
};

// ---- Signals ------------------------------------------------------------------------------------

// Samples, at t_k = k / fps, channels that follow a piecewise-constant target g through the
// critically damped system x'' = ω² (g − x) − 2ω x', solved exactly over each piece (e = x − g):
//     e(τ) = (e₀ + (v₀ + ω e₀) τ) e^(−ωτ),   v(τ) = (v₀ − ω (v₀ + ω e₀) τ) e^(−ωτ).
// Piece i runs from ends[i − 1] (from start ≤ 0 for i = 0) to ends[i]; target(i, g) fills g
// [channels]; after the last piece the target is 0. omega [channels]; returns [channels × frames].
template <typename Target>
Eigen::MatrixXf follow(double start, const std::vector<double> &ends, const std::vector<float> &omega, int frames, double fps,
		       Target target)
{
	const std::size_t channels = omega.size();
	Eigen::MatrixXf out(static_cast<Eigen::Index>(channels), frames);
	std::vector<double> x(channels, 0.0), v(channels, 0.0), g(channels, 0.0);
	std::size_t piece = 0;
	auto load = [&] {
		if (piece < ends.size())
			target(piece, g.data());
		else
			std::fill(g.begin(), g.end(), 0.0);
	};
	auto advance = [&](double dt) {
		for (std::size_t c = 0; c < channels; ++c) {
			const double w = omega[c], e = x[c] - g[c], a = v[c] + w * e, decay = std::exp(-w * dt);
			x[c] = g[c] + (e + a * dt) * decay;
			v[c] = (v[c] - w * a * dt) * decay;
		}
	};
	load();
	double t = start;
	for (int k = 0; k < frames; ++k) {
		const double tk = k / fps;
		while (piece < ends.size() && ends[piece] <= tk) {
			advance(ends[piece] - t);
			t = ends[piece];
			++piece;
			load();
		}
		advance(tk - t);
		t = tk;
		for (std::size_t c = 0; c < channels; ++c)
			out(static_cast<Eigen::Index>(c), k) = static_cast<float>(x[c]);
	}
	return out;
}

double smoothstep(double x)
{
	x = std::clamp(x, 0.0, 1.0);
	return x * x * (3.0 - 2.0 * x);
}

// The schedule of one sequence's speech: visemes as pieces, and the brow's emphasis as pieces.
struct SpeechPlan {
	double start = 0.0;
	std::vector<double> ends;
	std::vector<int> visemes;
	std::vector<float> gains; // stress
	std::vector<double> browEnds;
	std::vector<float> browLevels;
};

SpeechPlan planSpeech(Random &rng, const SynthSettings &s, double duration)
{
	SpeechPlan p;
	// The clip starts somewhere in a conversation, not at its first phoneme.
	p.start = -rng.uniform(0.0, 1.5);
	double t = p.start, browFree = p.start;
	auto push = [&](int viseme, double seconds, float gain) {
		t += seconds;
		p.ends.push_back(t);
		p.visemes.push_back(viseme);
		p.gains.push_back(gain);
	};
	auto visemeSeconds = [&] { return 1.0 / rng.uniform(s.visemesPerSecond); };
	if (rng.chance(0.5))
		push(kSil, rng.uniform(0.1, 0.8), 0.0f);
	while (t < duration) {
		const int words = rng.integer(s.minWordsPerPhrase, s.maxWordsPerPhrase);
		for (int w = 0; w < words; ++w) {
			const int syllables = 1 + rng.pick(kSyllableOdds);
			const int stressed = rng.integer(0, syllables - 1);
			for (int syllable = 0; syllable < syllables; ++syllable) {
				const bool stress = syllable == stressed;
				const auto gain = static_cast<float>(stress ? rng.uniform(1.15, 1.3) : rng.uniform(0.8, 1.0));
				if (rng.chance(0.85))
					push(kConsonants[rng.pick(kConsonantOdds)], visemeSeconds(), gain);
				if (rng.chance(0.15))
					push(kConsonants[rng.pick(kConsonantOdds)], visemeSeconds(), gain);
				const double vowelStart = t;
				push(kVowels[rng.pick(kVowelOdds)], visemeSeconds(), gain);
				// Brows rise a little ahead of the stressed vowel and come down after it.
				if (stress && rng.chance(0.4) && vowelStart - 0.05 >= browFree) {
					p.browEnds.push_back(vowelStart - 0.05);
					p.browLevels.push_back(0.0f);
					browFree = t + 0.15;
					p.browEnds.push_back(browFree);
					p.browLevels.push_back(static_cast<float>(rng.uniform(0.5, 1.0)));
				}
				if (rng.chance(0.35))
					push(kConsonants[rng.pick(kConsonantOdds)], visemeSeconds(), gain);
			}
			if (w + 1 < words && rng.chance(0.3))
				push(kSil, rng.uniform(0.05, 0.15), 0.0f);
		}
		push(kSil, rng.uniform(s.phrasePauseS), 0.0f);
	}
	return p;
}

struct Bump {
	double start = 0.0, seconds = 0.0;
	float amplitude = 0.0f;
	bool smile = false; // Neutral's tiny expressions
	float asymmetry = 0.0f;
};

// Blink lid closure at t: a raised-cosine close over kBlinkCloseFraction of the blink, then a slower open.
double blinkAt(const Bump &b, double t)
{
	const double p = (t - b.start) / b.seconds;
	if (p <= 0.0 || p >= 1.0)
		return 0.0;
	const double c = kBlinkCloseFraction;
	const double shape =
		p < c ? 0.5 - 0.5 * std::cos(std::numbers::pi * p / c) : 0.5 + 0.5 * std::cos(std::numbers::pi * (p - c) / (1.0 - c));
	return b.amplitude * shape;
}

// Neutral's tiny smile or frown at t: swells and fades as one raised-cosine period.
double bumpAt(const Bump &b, double t)
{
	const double p = (t - b.start) / b.seconds;
	if (p <= 0.0 || p >= 1.0)
		return 0.0;
	return b.amplitude * (0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * p));
}

std::string number(double x)
{
	char buf[32];
	std::snprintf(buf, sizeof buf, "%g", x);
	return buf;
}

Status checkValue(const char *name, double value, double lo, double hi)
{
	if (!(value >= lo && value <= hi))
		return invalidArgument("synthetic expression setting " + std::string(name) + " = " + number(value) + " is outside [" +
				       number(lo) + ", " + number(hi) + "]");
	return Status::ok();
}

Status checkRange(const char *name, const SynthRange &r, double lo, double hi)
{
	if (!(r.min >= lo && r.max <= hi && r.min <= r.max))
		return invalidArgument("synthetic expression setting " + std::string(name) + " = [" + number(r.min) + ", " + number(r.max) +
				       "] is not an ordered range within [" + number(lo) + ", " + number(hi) + "]");
	return Status::ok();
}

Status checkSettings(const SynthSettings &s)
{
	MOODCAM_TRY(checkValue("fps", s.fps, 1.0, 1000.0));
	MOODCAM_TRY(checkRange("visemesPerSecond", s.visemesPerSecond, 1.0, 50.0));
	MOODCAM_TRY(checkValue("minWordsPerPhrase", s.minWordsPerPhrase, 1, 100));
	MOODCAM_TRY(checkValue("maxWordsPerPhrase", s.maxWordsPerPhrase, s.minWordsPerPhrase, 100));
	MOODCAM_TRY(checkRange("phrasePauseS", s.phrasePauseS, 0.0, 10.0));
	MOODCAM_TRY(checkRange("articulationScale", s.articulationScale, 0.0, 2.0));
	MOODCAM_TRY(checkValue("jawOmega", s.jawOmega, 1.0, 1000.0));
	MOODCAM_TRY(checkValue("lipOmega", s.lipOmega, 1.0, 1000.0));
	MOODCAM_TRY(checkValue("browEmphasis", s.browEmphasis, 0.0, 1.0));
	MOODCAM_TRY(checkRange("blinkDurationS", s.blinkDurationS, 0.02, 1.0));
	// Blinks must not overlap: the shortest interval is longer than the longest blink.
	MOODCAM_TRY(checkRange("blinkIntervalS", s.blinkIntervalS, s.blinkDurationS.max, 1000.0));
	MOODCAM_TRY(checkValue("gazeAmplitude", s.gazeAmplitude, 0.0, 1.0));
	MOODCAM_TRY(checkRange("intensity", s.intensity, 0.0, 1.0));
	MOODCAM_TRY(checkValue("maxAsymmetry", s.maxAsymmetry, 0.0, 1.0));
	MOODCAM_TRY(checkValue("symmetricFraction", s.symmetricFraction, 0.0, 1.0));
	MOODCAM_TRY(checkRange("onsetS", s.onsetS, 0.0, 100.0));
	MOODCAM_TRY(checkValue("fluctuation", s.fluctuation, 0.0, 1.0));
	MOODCAM_TRY(checkValue("restingAsymmetry", s.restingAsymmetry, 0.0, 1.0));
	MOODCAM_TRY(checkValue("neutralAsymmetry", s.neutralAsymmetry, 0.0, 1.0));
	MOODCAM_TRY(checkValue("neutralExpressionMax", s.neutralExpressionMax, 0.0, 1.0));
	return Status::ok();
}

// The index of a shape by name; a missing or repeated name is an error that names it.
// The shapes a term names: "_*" both sides, left first; else the name itself.
std::vector<std::string> termShapes(std::string_view name)
{
	if (!name.ends_with("_*"))
		return { std::string(name) };
	const std::string base(name.substr(0, name.size() - 2));
	return { base + "_L", base + "_R" };
}

Result<int> findShape(const std::array<std::string, kNumExpressions> &names, std::string_view name)
{
	int found = -1;
	for (int j = 0; j < kNumExpressions; ++j) {
		if (names[j] != name)
			continue;
		if (found >= 0)
			return invalidArgument("expression shape '" + std::string(name) + "' appears twice among the shape names (" +
					       std::to_string(found) + " and " + std::to_string(j) + ")");
		found = j;
	}
	if (found < 0)
		return notFound("expression shape '" + std::string(name) +
				"', which the synthetic expression process uses, is not among the " + std::to_string(kNumExpressions) +
				" shape names");
	return found;
}

// ---- CSV ----------------------------------------------------------------------------------------

std::string_view trim(std::string_view s)
{
	while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
		s.remove_prefix(1);
	while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
		s.remove_suffix(1);
	return s;
}

void splitFields(std::string_view line, std::vector<std::string_view> &fields)
{
	fields.clear();
	for (;;) {
		const std::size_t comma = line.find(',');
		fields.push_back(trim(line.substr(0, comma)));
		if (comma == std::string_view::npos)
			return;
		line.remove_prefix(comma + 1);
	}
}

// A finite number, the whole field; from_chars is locale-independent.
bool parseNumber(std::string_view field, double &out)
{
	if (field.empty())
		return false;
	const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), out);
	return ec == std::errc() && end == field.data() + field.size() && std::isfinite(out);
}

} // namespace

const std::array<std::string, kNumExpressions> &ictShapeNames()
{
	static const std::array<std::string, kNumExpressions> names = {
		"browDown_L",	    "browDown_R",      "browInnerUp_L",	  "browInnerUp_R", "browOuterUp_L", "browOuterUp_R",
		"cheekPuff_L",	    "cheekPuff_R",     "cheekSquint_L",	  "cheekSquint_R", "eyeBlink_L",    "eyeBlink_R",
		"eyeLookDown_L",    "eyeLookDown_R",   "eyeLookIn_L",	  "eyeLookIn_R",   "eyeLookOut_L",  "eyeLookOut_R",
		"eyeLookUp_L",	    "eyeLookUp_R",     "eyeSquint_L",	  "eyeSquint_R",   "eyeWide_L",	    "eyeWide_R",
		"jawForward",	    "jawLeft",	       "jawOpen",	  "jawRight",	   "mouthClose",    "mouthDimple_L",
		"mouthDimple_R",    "mouthFrown_L",    "mouthFrown_R",	  "mouthFunnel",   "mouthLeft",	    "mouthLowerDown_L",
		"mouthLowerDown_R", "mouthPress_L",    "mouthPress_R",	  "mouthPucker",   "mouthRight",    "mouthRollLower",
		"mouthRollUpper",   "mouthShrugLower", "mouthShrugUpper", "mouthSmile_L",  "mouthSmile_R",  "mouthStretch_L",
		"mouthStretch_R",   "mouthUpperUp_L",  "mouthUpperUp_R",  "noseSneer_L",   "noseSneer_R",
	};
	return names;
}

ExpressionVector visibleTargetFloor(Expression t)
{
	ExpressionVector floor = ExpressionVector::Zero();
	const int e = static_cast<int>(t);
	if (e < 0 || e >= kNumTargetExpressions)
		return floor;
	for (const NamedTerm &n : kVisibleTerms[e])
		for (const std::string &full : termShapes(n.name))
			if (Result<int> index = findShape(ictShapeNames(), full))
				floor(*index) = n.weight;
	return floor;
}

Result<ExpressionSynth> ExpressionSynth::create(const std::array<std::string, kNumExpressions> &shapeNames, const SynthSettings &settings)
{
	MOODCAM_TRY(checkSettings(settings));
	ExpressionSynth synth;
	synth.settings_ = settings;

	Status failure;
	// Resolves named terms into indexed ones, "_*" into both sides; the first failure is kept.
	auto resolve = [&](const std::vector<NamedTerm> &named) {
		std::vector<Term> terms;
		for (const NamedTerm &n : named) {
			const std::vector<std::string> full = termShapes(n.name);
			for (std::size_t side = 0; side < full.size(); ++side) {
				Result<int> index = findShape(shapeNames, full[side]);
				if (!index) {
					if (failure.isOk())
						failure = index.status();
					continue;
				}
				const Side s = full.size() == 1 ? Side::Centre : side == 0 ? Side::Left : Side::Right;
				terms.push_back({ *index, n.weight, s });
			}
		}
		return terms;
	};
	auto resolvePair = [&](const char *base, int(&out)[2]) {
		for (int side = 0; side < 2; ++side) {
			Result<int> index = findShape(shapeNames, std::string(base) + (side == 0 ? "_L" : "_R"));
			if (!index) {
				if (failure.isOk())
					failure = index.status();
				continue;
			}
			out[side] = *index;
		}
	};

	// Speech: one follower channel per shape any viseme uses, each viseme a target over them.
	std::vector<std::vector<Term>> visemes;
	for (const std::vector<NamedTerm> &named : kVisemeTerms)
		visemes.push_back(resolve(named));
	for (const std::vector<Term> &terms : visemes) {
		for (const Term &term : terms) {
			const bool known = std::any_of(synth.speechChannels_.begin(), synth.speechChannels_.end(),
						       [&](const Channel &c) { return c.shape == term.shape; });
			if (!known) {
				const bool jaw = shapeNames[term.shape] == "jawOpen";
				synth.speechChannels_.push_back({ term.shape, jaw ? settings.jawOmega : settings.lipOmega, term.side });
			}
		}
	}
	for (const std::vector<Term> &terms : visemes) {
		std::vector<float> target(synth.speechChannels_.size(), 0.0f);
		for (const Term &term : terms)
			for (std::size_t c = 0; c < target.size(); ++c)
				if (synth.speechChannels_[c].shape == term.shape)
					target[c] = term.weight;
		synth.visemeTargets_.push_back(std::move(target));
	}

	for (int d = 0; d < kNumTargetExpressions; ++d)
		synth.prototypes_[d] = resolve(kPrototypeTerms[d]);
	synth.browEmphasis_ = resolve(kBrowEmphasisTerms);
	synth.resting_ = resolve(kRestingTerms);
	synth.smile_ = resolve(kSmileTerms);
	synth.frown_ = resolve(kFrownTerms);
	resolvePair("eyeBlink", synth.blink_);
	resolvePair("eyeWide", synth.eyeWide_);
	resolvePair("eyeLookIn", synth.lookIn_);
	resolvePair("eyeLookOut", synth.lookOut_);
	resolvePair("eyeLookUp", synth.lookUp_);
	resolvePair("eyeLookDown", synth.lookDown_);
	if (!failure.isOk())
		return failure;
	return synth;
}

bool ExpressionSynth::supports(Expression domain) noexcept
{
	const int d = static_cast<int>(domain);
	return d >= 0 && d < kNumTargetExpressions;
}

ExpressionVector ExpressionSynth::prototype(Expression domain) const
{
	ExpressionVector v = ExpressionVector::Zero();
	if (!supports(domain))
		return v;
	for (const Term &term : prototypes_[static_cast<int>(domain)])
		v[term.shape] += term.weight;
	return v;
}

ExpressionSequence ExpressionSynth::generate(Expression domain, int frames, std::uint64_t seed) const
{
	assert(supports(domain) && "generate() of a domain the process does not model");
	ExpressionSequence sequence;
	sequence.domain = domain;
	sequence.fps = settings_.fps;
	sequence.source = std::string("synthetic ") + expressionName(domain) + " seed " + std::to_string(seed);
	if (frames <= 0 || !supports(domain))
		return sequence;

	const SynthSettings &s = settings_;
	const double fps = s.fps;
	const double duration = frames / fps;
	Eigen::MatrixXf v = Eigen::MatrixXf::Zero(kNumExpressions, frames);
	// The weaker side keeps 1 − |a| of the stronger: a > 0 weakens the right, a < 0 the left.
	auto sideGain = [](Side side, double a) {
		if (side == Side::Left)
			return a < 0.0 ? 1.0 + a : 1.0;
		if (side == Side::Right)
			return a > 0.0 ? 1.0 - a : 1.0;
		return 1.0;
	};

	// The person: how much they articulate, on which side a little more, how their face rests.
	Random person(streamSeed(seed, domain, kPerson));
	const double articulation = person.uniform(s.articulationScale);
	const double articulationSide = person.uniform(-0.1, 0.1);
	const int restingCount = std::min<int>(person.integer(2, 4), static_cast<int>(resting_.size()));
	std::vector<int> restingPicks;
	while (static_cast<int>(restingPicks.size()) < restingCount) {
		const int pick = person.integer(0, static_cast<int>(resting_.size()) - 1);
		const float amount = static_cast<float>(person.uniform(0.0, s.restingAsymmetry));
		if (std::find(restingPicks.begin(), restingPicks.end(), pick) != restingPicks.end())
			continue;
		restingPicks.push_back(pick);
		v.row(resting_[pick].shape).array() += amount * resting_[pick].weight;
	}

	// Speech and the brows' emphasis.
	Random speechRng(streamSeed(seed, domain, kSpeech));
	const SpeechPlan plan = planSpeech(speechRng, s, duration);
	std::vector<float> omega;
	std::vector<double> channelGain;
	for (const Channel &c : speechChannels_) {
		omega.push_back(c.omega);
		const double side = c.side == Side::Left    ? 1.0 + 0.5 * articulationSide
				    : c.side == Side::Right ? 1.0 - 0.5 * articulationSide
							    : 1.0;
		channelGain.push_back(articulation * side);
	}
	const Eigen::MatrixXf speech = follow(plan.start, plan.ends, omega, frames, fps, [&](std::size_t i, double *g) {
		const std::vector<float> &target = visemeTargets_[plan.visemes[i]];
		for (std::size_t c = 0; c < target.size(); ++c)
			g[c] = plan.gains[i] * channelGain[c] * target[c];
	});
	for (std::size_t c = 0; c < speechChannels_.size(); ++c)
		v.row(speechChannels_[c].shape) += speech.row(static_cast<Eigen::Index>(c));
	const Eigen::MatrixXf brow = follow(plan.start, plan.browEnds, { kBrowOmega }, frames, fps,
					    [&](std::size_t i, double *g) { g[0] = plan.browLevels[i]; });
	for (const Term &term : browEmphasis_)
		v.row(term.shape) += (s.browEmphasis * term.weight) * brow.row(0);

	// Emotion.
	if (domain != Expression::Neutral) {
		Random rng(streamSeed(seed, domain, kEmotion));
		const double intensity = rng.uniform(s.intensity);
		double asymmetry;
		if (rng.chance(s.symmetricFraction)) {
			asymmetry = rng.uniform(-0.03, 0.03);
		} else {
			asymmetry = rng.uniform(std::min(0.05, static_cast<double>(s.maxAsymmetry)), s.maxAsymmetry);
			if (rng.chance(0.5))
				asymmetry = -asymmetry;
		}
		const std::vector<Term> &terms = prototypes_[static_cast<int>(domain)];
		std::vector<double> gains;
		for (const Term &term : terms) {
			// Both sides of a shape share the person's gain; only the asymmetry parts them.
			const bool pairedRight = term.side == Side::Right && !gains.empty();
			gains.push_back(pairedRight ? gains.back() : rng.uniform(0.85, 1.15));
		}
		const double onset = rng.uniform(s.onsetS);
		const double onsetFrom = rng.uniform(0.0, 0.3);
		const double split = rng.uniform(0.4, 0.8);
		const double slowHz = rng.uniform(0.1, 0.3), fastHz = rng.uniform(0.3, 0.7);
		const double slowPhase = rng.uniform(0.0, 2.0 * std::numbers::pi), fastPhase = rng.uniform(0.0, 2.0 * std::numbers::pi);
		for (int k = 0; k < frames; ++k) {
			const double t = k / fps;
			const double ramp = onset > 0.0 ? onsetFrom + (1.0 - onsetFrom) * smoothstep(t / onset) : 1.0;
			const double wobble = s.fluctuation * (split * std::sin(2.0 * std::numbers::pi * slowHz * t + slowPhase) +
							       (1.0 - split) * std::sin(2.0 * std::numbers::pi * fastHz * t + fastPhase));
			const double level = std::clamp(intensity * ramp * (1.0 + wobble), 0.0, 1.0);
			for (std::size_t i = 0; i < terms.size(); ++i)
				v(terms[i].shape, k) +=
					static_cast<float>(level * gains[i] * terms[i].weight * sideGain(terms[i].side, asymmetry));
		}
	} else {
		Random rng(streamSeed(seed, domain, kNeutral));
		std::vector<Bump> bumps;
		for (double t = rng.uniform(0.0, 3.0); t < duration;) {
			Bump b;
			b.start = t;
			b.seconds = rng.uniform(0.6, 2.0);
			b.amplitude = static_cast<float>(
				rng.uniform(std::min(0.03, static_cast<double>(s.neutralExpressionMax)), s.neutralExpressionMax));
			b.smile = rng.chance(0.6);
			b.asymmetry = static_cast<float>(rng.uniform(-s.neutralAsymmetry, s.neutralAsymmetry));
			bumps.push_back(b);
			t += b.seconds + rng.uniform(1.5, 6.0);
		}
		for (int k = 0; k < frames; ++k) {
			const double t = k / fps;
			for (const Bump &b : bumps) {
				const double level = bumpAt(b, t);
				if (level <= 0.0)
					continue;
				for (const Term &term : b.smile ? smile_ : frown_)
					v(term.shape, k) += static_cast<float>(level * term.weight * sideGain(term.side, b.asymmetry));
			}
		}
	}

	// Gaze: fixations joined by saccades; the eyes turn together (one eye in, the other out).
	{
		Random rng(streamSeed(seed, domain, kGaze));
		const double start = -rng.uniform(0.0, 1.0);
		std::vector<double> ends;
		std::vector<std::array<float, 2>> targets;
		for (double t = start; t < duration;) {
			t += rng.uniform(0.3, 2.0);
			ends.push_back(t);
			if (rng.chance(0.3)) {
				targets.push_back({ 0.0f, 0.0f });
			} else {
				const double h = rng.uniform(-1.0, 1.0), u = rng.uniform(-0.7, 0.7);
				targets.push_back({ static_cast<float>(h * s.gazeAmplitude), static_cast<float>(u * s.gazeAmplitude) });
			}
		}
		const Eigen::MatrixXf gaze = follow(start, ends, { kGazeOmega, kGazeOmega }, frames, fps, [&](std::size_t i, double *g) {
			g[0] = targets[i][0];
			g[1] = targets[i][1];
		});
		for (int k = 0; k < frames; ++k) {
			const float h = gaze(0, k), u = gaze(1, k);
			// h > 0 looks to the person's left: the left eye out, the right eye in.
			v(lookOut_[0], k) += std::max(h, 0.0f);
			v(lookIn_[1], k) += std::max(h, 0.0f);
			v(lookIn_[0], k) += std::max(-h, 0.0f);
			v(lookOut_[1], k) += std::max(-h, 0.0f);
			for (int side = 0; side < 2; ++side) {
				v(lookUp_[side], k) += std::max(u, 0.0f);
				v(lookDown_[side], k) += std::max(-u, 0.0f);
			}
		}
	}

	// Blinks: both lids together; a closing lid hides a widened eye.
	{
		Random rng(streamSeed(seed, domain, kBlink));
		std::vector<Bump> blinks;
		for (double t = rng.uniform(0.2, 3.0); t < duration; t += rng.uniform(s.blinkIntervalS)) {
			Bump b;
			b.start = t;
			b.seconds = rng.uniform(s.blinkDurationS);
			b.amplitude = static_cast<float>(rng.uniform(0.85, 1.0));
			blinks.push_back(b);
		}
		std::size_t next = 0;
		for (int k = 0; k < frames; ++k) {
			const double t = k / fps;
			while (next < blinks.size() && blinks[next].start + blinks[next].seconds <= t)
				++next;
			const float closed = next < blinks.size() ? static_cast<float>(blinkAt(blinks[next], t)) : 0.0f;
			for (int side = 0; side < 2; ++side) {
				v(blink_[side], k) += closed;
				v(eyeWide_[side], k) *= 1.0f - std::min(closed, 1.0f);
			}
		}
	}

	sequence.frames.resize(static_cast<std::size_t>(frames));
	for (int k = 0; k < frames; ++k)
		sequence.frames[k] = v.col(k).cwiseMax(0.0f).cwiseMin(1.0f);
	return sequence;
}

Eigen::MatrixXf stackFrames(const std::vector<ExpressionSequence> &sequences)
{
	Eigen::Index count = 0;
	for (const ExpressionSequence &sequence : sequences)
		count += static_cast<Eigen::Index>(sequence.frames.size());
	Eigen::MatrixXf out(kNumExpressions, count);
	Eigen::Index column = 0;
	for (const ExpressionSequence &sequence : sequences)
		for (const ExpressionVector &frame : sequence.frames)
			out.col(column++) = frame;
	return out;
}

Result<std::vector<ExpressionSequence>> readTrackCsv(const std::string &path, Expression domain)
{
	return readTrackCsv(path, domain, ictShapeNames());
}

Result<std::vector<ExpressionSequence>> readTrackCsv(const std::string &path, Expression domain,
						     const std::array<std::string, kNumExpressions> &shapeNames)
{
	const std::string where = "track CSV '" + path + "'";
	std::ifstream in(path, std::ios::binary);
	if (!in)
		return notFound(where + ": cannot open");
	auto lineError = [&](int line, const std::string &problem) {
		return invalidArgument(where + " line " + std::to_string(line) + ": " + problem);
	};

	std::string line;
	if (!std::getline(in, line))
		return invalidArgument(where + ": empty, there is no header");
	std::vector<std::string_view> fields;
	splitFields(line, fields);
	const std::vector<std::string> header(fields.begin(), fields.end());
	// The column of a name, -1 if there is none; a name given twice is ambiguous.
	auto column = [&](std::string_view name) -> Result<int> {
		const auto it = std::find(header.begin(), header.end(), name);
		if (it == header.end())
			return -1;
		if (std::find(it + 1, header.end(), name) != header.end())
			return lineError(1, "column '" + std::string(name) + "' appears twice in the header");
		return static_cast<int>(it - header.begin());
	};
	auto required = [&](std::string_view name) -> Result<int> {
		Result<int> c = column(name);
		if (c && *c < 0)
			return lineError(1, "the header has no column '" + std::string(name) + "'");
		return c;
	};
	Result<int> faceColumn = required("face");
	if (!faceColumn)
		return faceColumn.status();
	std::array<int, kNumExpressions> shapeColumns {};
	for (int j = 0; j < kNumExpressions; ++j) {
		Result<int> c = required(shapeNames[j]);
		if (!c)
			return c.status();
		shapeColumns[j] = *c;
	}
	Result<int> timeColumn = column("time_s");
	if (!timeColumn)
		return timeColumn.status();
	const bool timed = *timeColumn >= 0;

	std::vector<ExpressionSequence> sequences;
	std::vector<std::pair<int, int>> lines; // first and last file line of each sequence
	bool inRun = false;
	int lineNumber = 1, rows = 0, timedRows = 0;
	double firstTime = 0.0, lastTime = 0.0;
	while (std::getline(in, line)) {
		++lineNumber;
		if (trim(line).empty())
			continue;
		splitFields(line, fields);
		if (fields.size() != header.size())
			return lineError(lineNumber, "has " + std::to_string(fields.size()) + " fields, the header has " +
							     std::to_string(header.size()));
		++rows;
		double face = 0.0;
		if (!parseNumber(fields[*faceColumn], face))
			return lineError(lineNumber, "face is '" + std::string(fields[*faceColumn]) + "', not a number");
		if (face != 0.0 && face != 1.0)
			return lineError(lineNumber, "face is " + std::string(fields[*faceColumn]) + ", not 0 or 1");
		if (timed) {
			double t = 0.0;
			if (!parseNumber(fields[*timeColumn], t))
				return lineError(lineNumber, "time_s is '" + std::string(fields[*timeColumn]) + "', not a number");
			if (timedRows++ == 0)
				firstTime = t;
			lastTime = t;
		}
		if (face == 0.0) {
			inRun = false;
			continue;
		}
		ExpressionVector frame;
		for (int j = 0; j < kNumExpressions; ++j) {
			const std::string_view field = fields[shapeColumns[j]];
			double weight = 0.0;
			if (!parseNumber(field, weight))
				return lineError(lineNumber, shapeNames[j] + " is '" + std::string(field) + "', not a number");
			if (weight < -1e-3 || weight > 1.0 + 1e-3)
				return lineError(lineNumber, shapeNames[j] + " = " + std::string(field) + " is outside [0, 1]");
			frame[j] = static_cast<float>(std::clamp(weight, 0.0, 1.0));
		}
		if (!inRun) {
			ExpressionSequence sequence;
			sequence.domain = domain;
			sequences.push_back(std::move(sequence));
			lines.push_back({ lineNumber, lineNumber });
			inRun = true;
		}
		sequences.back().frames.push_back(frame);
		lines.back().second = lineNumber;
	}
	if (in.bad())
		return ioError(where + ": read failed after line " + std::to_string(lineNumber));
	if (sequences.empty())
		return invalidArgument(where + ": no rows with face = 1 (" + std::to_string(rows) + " data rows)");

	// The clip's frame rate from its time stamps, which moodcam-track writes for every row.
	float fps = 30.0f;
	if (timedRows >= 2 && lastTime > firstTime)
		fps = static_cast<float>((timedRows - 1) / (lastTime - firstTime));
	for (std::size_t i = 0; i < sequences.size(); ++i) {
		sequences[i].fps = fps;
		sequences[i].source = path + ":rows " + std::to_string(lines[i].first) + "-" + std::to_string(lines[i].second);
	}
	return sequences;
}

} // namespace moodcam::train
