// The synthetic expression process: determinism, ranges, emotion, speech, blinks; the track CSV importer.
#include "tools/train/expression_data.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

using namespace moodcam;
using namespace moodcam::train;

namespace {

constexpr Expression kAllDomains[] = { Expression::Neutral,   Expression::Happy,     Expression::Sad,	 Expression::Angry,
				       Expression::Surprised, Expression::Disgusted, Expression::Fearful };

int shape(const char *name)
{
	const auto &names = ictShapeNames();
	const auto it = std::find(names.begin(), names.end(), name);
	EXPECT_NE(it, names.end()) << name;
	return static_cast<int>(it - names.begin());
}

ExpressionSynth makeSynth(const SynthSettings &settings = {})
{
	Result<ExpressionSynth> synth = ExpressionSynth::create(ictShapeNames(), settings);
	EXPECT_TRUE(synth.isOk()) << synth.status().message();
	return std::move(synth).value();
}

std::vector<ExpressionSequence> batch(const ExpressionSynth &synth, Expression domain, int count, int frames, std::uint64_t firstSeed = 0)
{
	std::vector<ExpressionSequence> sequences;
	for (int i = 0; i < count; ++i)
		sequences.push_back(synth.generate(domain, frames, firstSeed + static_cast<std::uint64_t>(i)));
	return sequences;
}

Eigen::VectorXf track(const ExpressionSequence &sequence, int j)
{
	Eigen::VectorXf x(static_cast<Eigen::Index>(sequence.frames.size()));
	for (std::size_t k = 0; k < sequence.frames.size(); ++k)
		x[static_cast<Eigen::Index>(k)] = sequence.frames[k][j];
	return x;
}

double variance(const Eigen::VectorXf &x)
{
	const double mean = x.mean();
	return (x.array() - mean).square().mean();
}

// Mean squared second difference: ≈ 6 σ² for white noise, ≪ σ² for a signal that is smooth at the frame rate.
double secondDifferencePower(const Eigen::VectorXf &x)
{
	const Eigen::Index n = x.size();
	return (x.segment(2, n - 2) - 2.0f * x.segment(1, n - 2) + x.segment(0, n - 2)).array().square().mean();
}

// Upward crossings of 0.5.
int countBlinks(const Eigen::VectorXf &x)
{
	int blinks = 0;
	for (Eigen::Index k = 1; k < x.size(); ++k)
		blinks += x[k - 1] < 0.5f && x[k] >= 0.5f;
	return blinks;
}

// A file under the system's temporary folder, unique to this test, removed at the end.
class TempFile
{
public:
	explicit TempFile(const std::string &stem)
	{
		std::random_device device;
		path_ = (std::filesystem::temp_directory_path() /
			 ("moodcam_" + stem + "_" + std::to_string(device()) + "_" + std::to_string(device()) + ".csv"))
				.string();
	}
	~TempFile()
	{
		std::error_code ignored;
		std::filesystem::remove(path_, ignored);
	}
	TempFile(const TempFile &) = delete;
	TempFile &operator=(const TempFile &) = delete;

	const std::string &path() const { return path_; }
	void write(const std::string &text) const { std::ofstream(path_, std::ios::binary) << text; }

private:
	std::string path_;
};

// The moodcam-track header, in the order moodcam-track writes it.
std::vector<std::string> trackHeader()
{
	std::vector<std::string> header = { "time_s", "face", "yaw_deg", "pitch_deg", "roll_deg", "tx_cm", "ty_cm", "tz_cm", "focal_px" };
	header.insert(header.end(), ictShapeNames().begin(), ictShapeNames().end());
	header.push_back("reprojection_px");
	return header;
}

// A distinct weight for every (row, shape): (7 j + 3 row) mod 100 / 100.
float expectedWeight(int row, int j) { return static_cast<float>((7 * j + 3 * row) % 100) / 100.0f; }

// A track CSV of rows at 25 fps whose face flags are `faces`, with the columns in `order` (indices into
// trackHeader()); `edit` may change a field before it is written: edit(row, name, text).
template <typename Edit> std::string makeCsv(const std::vector<int> &faces, const std::vector<int> &order, Edit edit)
{
	const std::vector<std::string> header = trackHeader();
	std::string text;
	for (std::size_t i = 0; i < order.size(); ++i)
		text += (i ? "," : "") + header[order[i]];
	text += "\n";
	for (std::size_t row = 0; row < faces.size(); ++row) {
		for (std::size_t i = 0; i < order.size(); ++i) {
			const std::string &name = header[order[i]];
			std::string field;
			char buf[32];
			if (name == "time_s") {
				std::snprintf(buf, sizeof buf, "%.4f", row / 25.0);
				field = buf;
			} else if (name == "face") {
				field = std::to_string(faces[row]);
			} else if (faces[row]) {
				const auto it = std::find(ictShapeNames().begin(), ictShapeNames().end(), name);
				const float value =
					it == ictShapeNames().end()
						? 1.5f
						: expectedWeight(static_cast<int>(row), static_cast<int>(it - ictShapeNames().begin()));
				std::snprintf(buf, sizeof buf, "%.4f", value);
				field = buf;
			}
			edit(static_cast<int>(row), name, field);
			text += (i ? "," : "") + field;
		}
		text += "\n";
	}
	return text;
}

std::vector<int> reversedOrder()
{
	std::vector<int> order(trackHeader().size());
	for (std::size_t i = 0; i < order.size(); ++i)
		order[i] = static_cast<int>(order.size() - 1 - i);
	return order;
}

const auto kNoEdit = [](int, const std::string &, std::string &) {};

} // namespace

TEST(ExpressionSynth, SupportsEveryDomain)
{
	for (Expression d : kAllDomains)
		EXPECT_TRUE(ExpressionSynth::supports(d)) << expressionName(d);
	EXPECT_FALSE(ExpressionSynth::supports(static_cast<Expression>(kNumTargetExpressions)));
}

TEST(ExpressionSynth, SameSeedSameFramesWhateverCameBefore)
{
	const ExpressionSynth a = makeSynth(), b = makeSynth();
	const ExpressionSequence first = a.generate(Expression::Happy, 120, 12);
	(void)a.generate(Expression::Sad, 50, 3);
	(void)b.generate(Expression::Angry, 70, 12);
	const ExpressionSequence again = a.generate(Expression::Happy, 120, 12);
	const ExpressionSequence other = b.generate(Expression::Happy, 120, 12);
	ASSERT_EQ(first.frames.size(), 120u);
	EXPECT_EQ(first.domain, Expression::Happy);
	EXPECT_EQ(first.fps, 30.0f);
	EXPECT_EQ(first.source, "synthetic happy seed 12");
	for (std::size_t k = 0; k < first.frames.size(); ++k) {
		EXPECT_EQ(first.frames[k], again.frames[k]) << "frame " << k;
		EXPECT_EQ(first.frames[k], other.frames[k]) << "frame " << k;
	}
}

TEST(ExpressionSynth, OtherSeedOrDomainOtherFrames)
{
	const ExpressionSynth synth = makeSynth();
	const Eigen::MatrixXf base = stackFrames({ synth.generate(Expression::Neutral, 90, 5) });
	const Eigen::MatrixXf seed = stackFrames({ synth.generate(Expression::Neutral, 90, 6) });
	const Eigen::MatrixXf domain = stackFrames({ synth.generate(Expression::Happy, 90, 5) });
	// Speech differs too, not only the emotion: the domains are drawn independently.
	const int jaw = shape("jawOpen");
	EXPECT_GT((base - seed).cwiseAbs().maxCoeff(), 0.05f);
	EXPECT_GT((base.row(jaw) - domain.row(jaw)).cwiseAbs().maxCoeff(), 0.05f);
}

TEST(ExpressionSynth, LongerSequenceBeginsWithTheShorter)
{
	const ExpressionSynth synth = makeSynth();
	const ExpressionSequence shorter = synth.generate(Expression::Fearful, 60, 9);
	const ExpressionSequence longer = synth.generate(Expression::Fearful, 200, 9);
	for (std::size_t k = 0; k < shorter.frames.size(); ++k)
		EXPECT_EQ(shorter.frames[k], longer.frames[k]) << "frame " << k;
	EXPECT_TRUE(synth.generate(Expression::Happy, 0, 1).frames.empty());
}

TEST(ExpressionSynth, WeightsAreFiniteAndInRangeGazeSmall)
{
	const ExpressionSynth synth = makeSynth();
	const float gazeLimit = synth.settings().gazeAmplitude + 1e-3f;
	const int gaze[] = { shape("eyeLookDown_L"), shape("eyeLookDown_R"), shape("eyeLookIn_L"), shape("eyeLookIn_R"),
			     shape("eyeLookOut_L"),  shape("eyeLookOut_R"),  shape("eyeLookUp_L"), shape("eyeLookUp_R") };
	for (Expression d : kAllDomains) {
		const Eigen::MatrixXf x = stackFrames(batch(synth, d, 10, 300, 100));
		EXPECT_TRUE(x.allFinite()) << expressionName(d);
		EXPECT_GE(x.minCoeff(), 0.0f) << expressionName(d);
		EXPECT_LE(x.maxCoeff(), 1.0f) << expressionName(d);
		for (int j : gaze)
			EXPECT_LE(x.row(j).maxCoeff(), gazeLimit) << expressionName(d) << " " << ictShapeNames()[j];
		float gazeMotion = 0.0f;
		for (int j : gaze)
			gazeMotion = std::max(gazeMotion, x.row(j).maxCoeff());
		EXPECT_GT(gazeMotion, 0.05f) << expressionName(d) << ": the eyes never move";
	}
}

TEST(ExpressionSynth, PrototypesFollowEmfacs)
{
	const ExpressionSynth synth = makeSynth();
	EXPECT_TRUE(synth.prototype(Expression::Neutral).isZero());
	const ExpressionVector happy = synth.prototype(Expression::Happy);
	EXPECT_GT(happy[shape("mouthSmile_L")], 0.5f);
	EXPECT_EQ(happy[shape("mouthSmile_L")], happy[shape("mouthSmile_R")]);
	EXPECT_GT(happy[shape("cheekSquint_R")], 0.5f);
	EXPECT_EQ(happy[shape("jawOpen")], 0.0f);
	EXPECT_GT(synth.prototype(Expression::Surprised)[shape("jawOpen")], 0.3f);
	EXPECT_GT(synth.prototype(Expression::Fearful)[shape("mouthStretch_R")], 0.3f);
	EXPECT_GT(synth.prototype(Expression::Disgusted)[shape("noseSneer_L")], 0.5f);
	EXPECT_GT(synth.prototype(Expression::Angry)[shape("mouthPress_L")], 0.5f);
	EXPECT_GT(synth.prototype(Expression::Sad)[shape("mouthFrown_R")], 0.5f);
	for (Expression d : kAllDomains)
		EXPECT_TRUE((synth.prototype(d).array() >= 0.0f && synth.prototype(d).array() <= 1.0f).all()) << expressionName(d);
}

TEST(VisibleTargetFloor, NamesTheActionUnitsEachTargetIsToldBy)
{
	const auto &names = ictShapeNames();
	const auto at = [&](Expression e, const char *shape) {
		const int i = static_cast<int>(std::find(names.begin(), names.end(), shape) - names.begin());
		EXPECT_LT(i, fit::kNumExpressions) << shape;
		return visibleTargetFloor(e)(i);
	};
	EXPECT_EQ(visibleTargetFloor(Expression::Neutral).sum(), 0.0f);
	EXPECT_EQ(visibleTargetFloor(Expression::Happy).sum(), 0.0f) << "the generator's smile is seen as it is";
	EXPECT_EQ(at(Expression::Sad, "browInnerUp_L"), 1.0f);
	EXPECT_EQ(at(Expression::Sad, "mouthFrown_R"), 1.0f);
	EXPECT_EQ(at(Expression::Angry, "browDown_L"), 1.0f);
	EXPECT_EQ(at(Expression::Angry, "browDown_R"), 1.0f);
	EXPECT_GT(at(Expression::Angry, "mouthUpperUp_L"), 0.5f) << "the snarl bares the teeth";
	EXPECT_GT(at(Expression::Surprised, "jawOpen"), 0.5f);
	EXPECT_EQ(at(Expression::Surprised, "eyeWide_R"), 1.0f);
	for (int e = 0; e < kNumTargetExpressions; ++e) {
		const ExpressionVector f = visibleTargetFloor(static_cast<Expression>(e));
		EXPECT_GE(f.minCoeff(), 0.0f);
		EXPECT_LE(f.maxCoeff(), 1.0f);
		// Both sides alike: a floor never makes a face one-sided.
		for (int j = 0; j < fit::kNumExpressions; ++j)
			if (names[j].ends_with("_L")) {
				const std::string right = names[j].substr(0, names[j].size() - 2) + "_R";
				const int k = static_cast<int>(std::find(names.begin(), names.end(), right) - names.begin());
				EXPECT_EQ(f(j), f(k)) << names[j];
			}
	}
}

TEST(ExpressionSynth, EachEmotionMovesItsPrototypeShapes)
{
	const ExpressionSynth synth = makeSynth();
	const ExpressionVector neutral = stackFrames(batch(synth, Expression::Neutral, 20, 150)).rowwise().mean();
	for (Expression d : kAllDomains) {
		if (d == Expression::Neutral)
			continue;
		const ExpressionVector mean = stackFrames(batch(synth, d, 20, 150)).rowwise().mean();
		const ExpressionVector prototype = synth.prototype(d);
		for (int j = 0; j < fit::kNumExpressions; ++j) {
			if (prototype[j] < 0.3f)
				continue;
			EXPECT_GT(mean[j] - neutral[j], 0.4f * prototype[j]) << expressionName(d) << " " << ictShapeNames()[j];
		}
	}
	const ExpressionVector happy = stackFrames(batch(synth, Expression::Happy, 20, 150)).rowwise().mean();
	EXPECT_GT(happy[shape("mouthSmile_L")], neutral[shape("mouthSmile_L")] + 0.3f);
	EXPECT_GT(happy[shape("mouthSmile_R")], neutral[shape("mouthSmile_R")] + 0.3f);
}

TEST(ExpressionSynth, DomainsAreSeparableByNearestCentroid)
{
	const ExpressionSynth synth = makeSynth();
	std::vector<ExpressionVector> centroids;
	for (Expression d : kAllDomains)
		centroids.push_back(stackFrames(batch(synth, d, 20, 150)).rowwise().mean());
	int right = 0, total = 0;
	for (Expression d : kAllDomains) {
		const Eigen::MatrixXf x = stackFrames(batch(synth, d, 20, 150, 1000));
		for (Eigen::Index k = 0; k < x.cols(); ++k) {
			int best = 0;
			for (int c = 1; c < kNumTargetExpressions; ++c)
				if ((x.col(k) - centroids[c]).squaredNorm() < (x.col(k) - centroids[best]).squaredNorm())
					best = c;
			right += best == static_cast<int>(d);
			++total;
		}
	}
	EXPECT_GT(static_cast<double>(right) / total, 0.85);
}

TEST(ExpressionSynth, EmotionIsNotConstant)
{
	const ExpressionSynth synth = makeSynth();
	const int smile = shape("mouthSmile_L");
	std::vector<float> means;
	for (const ExpressionSequence &sequence : batch(synth, Expression::Happy, 20, 150)) {
		const Eigen::VectorXf x = track(sequence, smile);
		means.push_back(x.mean());
		EXPECT_LT(x[0], x.tail(60).mean()) << sequence.source << ": no onset";
		EXPECT_GT(std::sqrt(variance(x.tail(120))), 0.005) << sequence.source << ": the level never changes";
	}
	EXPECT_GT(*std::max_element(means.begin(), means.end()) - *std::min_element(means.begin(), means.end()), 0.2f);
}

TEST(ExpressionSynth, EveryoneTalksSmoothly)
{
	const ExpressionSynth synth = makeSynth();
	const int jaw = shape("jawOpen");
	const int lips[] = { shape("mouthFunnel"), shape("mouthPucker"), shape("mouthStretch_L"), shape("mouthLowerDown_R") };
	for (Expression d : kAllDomains) {
		for (const ExpressionSequence &sequence : batch(synth, d, 10, 150, 50)) {
			const Eigen::VectorXf x = track(sequence, jaw);
			const double v = variance(x);
			EXPECT_GT(std::sqrt(v), 0.04) << sequence.source << ": the jaw hardly moves";
			EXPECT_LT(secondDifferencePower(x), 0.3 * v) << sequence.source << ": the jaw is not smooth";
			double lipMotion = 0.0;
			for (int j : lips)
				lipMotion += std::sqrt(variance(track(sequence, j)));
			EXPECT_GT(lipMotion, 0.05) << sequence.source << ": the lips hardly move";
		}
	}
}

TEST(ExpressionSynth, EyesBlinkTogetherEveryFewSeconds)
{
	const ExpressionSynth synth = makeSynth();
	const int left = shape("eyeBlink_L"), right = shape("eyeBlink_R");
	int blinks = 0;
	for (Expression d : kAllDomains) {
		for (const ExpressionSequence &sequence : batch(synth, d, 5, 300)) {
			const Eigen::VectorXf l = track(sequence, left);
			EXPECT_EQ(l, track(sequence, right)) << sequence.source;
			const int n = countBlinks(l);
			EXPECT_GE(n, 1) << sequence.source << ": no blink in 10 s";
			EXPECT_LE(n, 6) << sequence.source << ": too many blinks in 10 s";
			// A blink is brief: the lid is mostly open.
			EXPECT_LT((l.array() > 0.5f).count(), 40) << sequence.source;
			blinks += n;
		}
	}
	// Every 2..6 s: some 2.5 blinks in 10 s.
	const double perSequence = blinks / (7.0 * 5.0);
	EXPECT_GT(perSequence, 1.5);
	EXPECT_LT(perSequence, 4.0);
}

TEST(ExpressionSynth, AsymmetryVariesAcrossSequences)
{
	const ExpressionSynth synth = makeSynth();
	const int left = shape("mouthSmile_L"), right = shape("mouthSmile_R");
	int leftStronger = 0, rightStronger = 0, symmetric = 0;
	for (const ExpressionSequence &sequence : batch(synth, Expression::Happy, 40, 150)) {
		const double difference = track(sequence, left).mean() - track(sequence, right).mean();
		leftStronger += difference > 0.05;
		rightStronger += difference < -0.05;
		symmetric += std::abs(difference) < 0.03;
	}
	EXPECT_GE(leftStronger, 5);
	EXPECT_GE(rightStronger, 5);
	EXPECT_GE(symmetric, 3);
}

TEST(ExpressionSynth, NeutralIsACloudOfTinyExpressions)
{
	const ExpressionSynth synth = makeSynth();
	const Eigen::MatrixXf x = stackFrames(batch(synth, Expression::Neutral, 20, 300));
	for (const char *name : { "mouthSmile_L", "mouthSmile_R", "mouthFrown_L", "mouthFrown_R" }) {
		EXPECT_LE(x.row(shape(name)).maxCoeff(), 0.15f + 1e-6f) << name;
		EXPECT_GT(x.row(shape(name)).maxCoeff(), 0.02f) << name << ": never there";
	}
	for (const char *name : { "noseSneer_L", "cheekPuff_L", "jawLeft", "mouthLeft" })
		EXPECT_EQ(x.row(shape(name)).maxCoeff(), 0.0f) << name;
}

TEST(ExpressionSynth, MissingShapeIsNamed)
{
	std::array<std::string, fit::kNumExpressions> names = ictShapeNames();
	names[static_cast<std::size_t>(shape("mouthSmile_L"))] = "mouthSmileLeft";
	Result<ExpressionSynth> synth = ExpressionSynth::create(names);
	ASSERT_FALSE(synth.isOk());
	EXPECT_NE(synth.status().message().find("'mouthSmile_L'"), std::string::npos) << synth.status().message();

	// A shape the process never uses may be called anything.
	names = ictShapeNames();
	names[static_cast<std::size_t>(shape("cheekPuff_L"))] = "somethingElse";
	EXPECT_TRUE(ExpressionSynth::create(names).isOk());

	names = ictShapeNames();
	names[static_cast<std::size_t>(shape("cheekPuff_L"))] = "jawOpen";
	synth = ExpressionSynth::create(names);
	ASSERT_FALSE(synth.isOk());
	EXPECT_NE(synth.status().message().find("'jawOpen' appears twice"), std::string::npos) << synth.status().message();
}

TEST(ExpressionSynth, BadSettingIsNamed)
{
	SynthSettings settings;
	settings.fps = 0.0f;
	Result<ExpressionSynth> synth = ExpressionSynth::create(ictShapeNames(), settings);
	ASSERT_FALSE(synth.isOk());
	EXPECT_NE(synth.status().message().find("fps"), std::string::npos) << synth.status().message();

	settings = {};
	settings.intensity = { 0.9f, 0.5f };
	synth = ExpressionSynth::create(ictShapeNames(), settings);
	ASSERT_FALSE(synth.isOk());
	EXPECT_NE(synth.status().message().find("intensity"), std::string::npos) << synth.status().message();
}

TEST(ExpressionSynth, SettingsChangeTheProcess)
{
	SynthSettings settings;
	settings.fps = 60.0f;
	settings.gazeAmplitude = 0.0f;
	settings.intensity = { 1.0f, 1.0f };
	const ExpressionSynth synth = makeSynth(settings);
	const ExpressionSequence sequence = synth.generate(Expression::Happy, 240, 4);
	EXPECT_EQ(sequence.fps, 60.0f);
	const Eigen::MatrixXf x = stackFrames({ sequence });
	EXPECT_EQ(x.row(shape("eyeLookOut_L")).maxCoeff(), 0.0f);
	EXPECT_GT(x.row(shape("mouthSmile_L")).tail(120).mean() + x.row(shape("mouthSmile_R")).tail(120).mean(), 2.0f * 0.75f);
}

TEST(ExpressionData, StackFramesInOrder)
{
	ExpressionSequence a, b;
	a.frames.assign(2, ExpressionVector::Constant(0.1f));
	b.frames.assign(3, ExpressionVector::Constant(0.2f));
	b.frames[2][5] = 0.9f;
	const Eigen::MatrixXf x = stackFrames({ a, b });
	ASSERT_EQ(x.rows(), fit::kNumExpressions);
	ASSERT_EQ(x.cols(), 5);
	EXPECT_EQ(x(0, 1), 0.1f);
	EXPECT_EQ(x(0, 2), 0.2f);
	EXPECT_EQ(x(5, 4), 0.9f);
	EXPECT_EQ(stackFrames({}).cols(), 0);
}

TEST(TrackCsv, FaceRunsBecomeSequencesWhateverTheColumnOrder)
{
	const TempFile file("expression_data_runs");
	// Lines 2..4 a face, line 5 none, lines 6..7 a face.
	file.write(makeCsv({ 1, 1, 1, 0, 1, 1 }, reversedOrder(), kNoEdit));
	Result<std::vector<ExpressionSequence>> read = readTrackCsv(file.path(), Expression::Surprised);
	ASSERT_TRUE(read.isOk()) << read.status().message();
	ASSERT_EQ(read->size(), 2u);
	const ExpressionSequence &first = (*read)[0], &second = (*read)[1];
	EXPECT_EQ(first.domain, Expression::Surprised);
	EXPECT_NEAR(first.fps, 25.0f, 1e-2f);
	EXPECT_EQ(first.source, file.path() + ":rows 2-4");
	EXPECT_EQ(second.source, file.path() + ":rows 6-7");
	ASSERT_EQ(first.frames.size(), 3u);
	ASSERT_EQ(second.frames.size(), 2u);
	for (int j = 0; j < fit::kNumExpressions; ++j) {
		EXPECT_FLOAT_EQ(first.frames[0][j], expectedWeight(0, j)) << ictShapeNames()[j];
		EXPECT_FLOAT_EQ(first.frames[2][j], expectedWeight(2, j)) << ictShapeNames()[j];
		EXPECT_FLOAT_EQ(second.frames[0][j], expectedWeight(4, j)) << ictShapeNames()[j];
		EXPECT_FLOAT_EQ(second.frames[1][j], expectedWeight(5, j)) << ictShapeNames()[j];
	}
}

TEST(TrackCsv, WeightsJustOutsideRangeAreClamped)
{
	const TempFile file("expression_data_clamp");
	file.write(makeCsv({ 1 }, reversedOrder(), [](int, const std::string &name, std::string &field) {
		if (name == "jawOpen")
			field = "1.0005";
		if (name == "mouthClose")
			field = "-0.0004";
	}));
	Result<std::vector<ExpressionSequence>> read = readTrackCsv(file.path(), Expression::Happy);
	ASSERT_TRUE(read.isOk()) << read.status().message();
	EXPECT_EQ((*read)[0].frames[0][shape("jawOpen")], 1.0f);
	EXPECT_EQ((*read)[0].frames[0][shape("mouthClose")], 0.0f);
	EXPECT_EQ((*read)[0].fps, 30.0f); // one row: no frame rate to be had from time_s
}

TEST(TrackCsv, BadFilesNameTheFileLineAndProblem)
{
	struct Case {
		const char *what;
		std::vector<int> faces;
		std::vector<int> order;
		std::function<void(int, const std::string &, std::string &)> edit;
		std::vector<std::string> expected;
	};
	std::vector<int> withoutSneer = reversedOrder();
	const std::vector<std::string> header = trackHeader();
	withoutSneer.erase(std::find_if(withoutSneer.begin(), withoutSneer.end(), [&](int i) { return header[i] == "noseSneer_R"; }));
	const std::vector<Case> cases = {
		{ "missing column", { 1, 1 }, withoutSneer, kNoEdit, { "line 1", "noseSneer_R" } },
		{ "bad number",
		  { 1, 1, 0, 1 },
		  reversedOrder(),
		  [](int row, const std::string &name, std::string &field) {
			  if (row == 3 && name == "eyeWide_L")
				  field = "0.3x";
		  },
		  { "line 5", "eyeWide_L", "'0.3x'", "not a number" } },
		{ "weight out of range",
		  { 1, 1, 1 },
		  reversedOrder(),
		  [](int row, const std::string &name, std::string &field) {
			  if (row == 1 && name == "mouthSmile_R")
				  field = "1.2";
		  },
		  { "line 3", "mouthSmile_R", "outside [0, 1]" } },
		{ "negative weight",
		  { 1 },
		  reversedOrder(),
		  [](int, const std::string &name, std::string &field) {
			  if (name == "browDown_L")
				  field = "-0.01";
		  },
		  { "line 2", "browDown_L", "outside [0, 1]" } },
		{ "missing weight in a face row",
		  { 0, 1 },
		  reversedOrder(),
		  [](int row, const std::string &name, std::string &field) {
			  if (row == 1 && name == "jawOpen")
				  field.clear();
		  },
		  { "line 3", "jawOpen", "not a number" } },
		{ "face not a flag",
		  { 1, 1 },
		  reversedOrder(),
		  [](int row, const std::string &name, std::string &field) {
			  if (row == 1 && name == "face")
				  field = "2";
		  },
		  { "line 3", "face", "not 0 or 1" } },
		{ "no face rows", { 0, 0, 0 }, reversedOrder(), kNoEdit, { "no rows with face = 1" } },
	};
	for (const Case &c : cases) {
		const TempFile file("expression_data_bad");
		file.write(makeCsv(c.faces, c.order, c.edit));
		Result<std::vector<ExpressionSequence>> read = readTrackCsv(file.path(), Expression::Sad);
		ASSERT_FALSE(read.isOk()) << c.what;
		const std::string &message = read.status().message();
		EXPECT_NE(message.find(file.path()), std::string::npos) << c.what << ": " << message;
		for (const std::string &part : c.expected)
			EXPECT_NE(message.find(part), std::string::npos) << c.what << ": '" << part << "' not in: " << message;
	}
}

TEST(TrackCsv, TruncatedRowAndMissingFile)
{
	const TempFile file("expression_data_truncated");
	std::string text = makeCsv({ 1, 1 }, reversedOrder(), kNoEdit);
	text.resize(text.rfind(',', text.size() - 2)); // the last row loses its last field and newline
	file.write(text);
	Result<std::vector<ExpressionSequence>> read = readTrackCsv(file.path(), Expression::Sad);
	ASSERT_FALSE(read.isOk());
	EXPECT_NE(read.status().message().find("line 3"), std::string::npos) << read.status().message();
	EXPECT_NE(read.status().message().find("fields"), std::string::npos) << read.status().message();

	const TempFile missing("expression_data_missing");
	read = readTrackCsv(missing.path(), Expression::Sad);
	ASSERT_FALSE(read.isOk());
	EXPECT_NE(read.status().message().find(missing.path()), std::string::npos) << read.status().message();
}
