// moodcam-train end to end: a short training writes a bundle the box loads and a loss plot;
// real data comes in as moodcam-track CSV; bad arguments and files get clear messages.
#include "core/nn/mlp.hpp"
#include "core/nn/model_file.hpp"
#include "core/transform/expression_mapper.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/train/expression_data.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace moodcam {
namespace {

using test::binPath;
using test::runProcess;

std::vector<std::string> quick(const test::TempDir &dir)
{
	return { binPath("moodcam-train"), "--steps", "40", "--sequences", "2", "--frames", "60", "--out", dir / "maps.mcm" };
}

TEST(MoodcamTrainCli, WritesABundleTheBoxLoadsAndALossPlot)
{
	test::TempDir dir;
	auto args = quick(dir);
	args.insert(args.end(), { "--targets", "happy,sad", "--plots", dir / "plots" });
	const auto r = runProcess(args);
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.out.find("happy: 240 neutral and 240 happy samples (mirrored copies included), 40 steps of 64"), std::string::npos)
		<< r.out;
	EXPECT_NE(r.out.find("int8 vs float: G mean"), std::string::npos);
	auto file = nn::ModelFile::readFile(dir / "maps.mcm");
	ASSERT_TRUE(file) << file.status().message();
	auto mapper = transform::ExpressionMapper::load(*file, nn::referenceKernels());
	ASSERT_TRUE(mapper) << mapper.status().message();
	EXPECT_TRUE(mapper->has(Expression::Happy));
	EXPECT_TRUE(mapper->has(Expression::Sad));
	EXPECT_FALSE(mapper->has(Expression::Angry));
	EXPECT_GT(std::filesystem::file_size(dir / "plots/loss_happy.png"), 2000u);
	EXPECT_TRUE(std::filesystem::exists(dir / "plots/loss_sad.png"));
}

// Every target in a bundle carries the floor of the table, trained or merged: a merge of a bundle
// on its own replaces an old floor with the table's and leaves the networks byte for byte.
TEST(MoodcamTrainCli, BundlesCarryTheTargetsVisibleFloors)
{
	test::TempDir dir;
	auto args = quick(dir);
	args.insert(args.end(), { "--targets", "sad,surprised" });
	ASSERT_EQ(runProcess(args).exitCode, 0);
	const auto floorOf = [](const nn::ModelFile &file, const char *name) {
		auto floor = nn::readFloats(file, std::string(name) + ".floor", { fit::kNumExpressions });
		EXPECT_TRUE(floor) << floor.status().message();
		return floor ? *floor : std::vector<float>();
	};
	const auto expect = [](Expression e) {
		const train::ExpressionVector v = train::visibleTargetFloor(e);
		return std::vector<float>(v.data(), v.data() + v.size());
	};
	auto trained = nn::ModelFile::readFile(dir / "maps.mcm");
	ASSERT_TRUE(trained) << trained.status().message();
	EXPECT_EQ(floorOf(*trained, "sad"), expect(Expression::Sad));
	EXPECT_EQ(floorOf(*trained, "surprised"), expect(Expression::Surprised));

	// An old bundle's floor (here all ones) gives way to the table's.
	nn::ModelFile old;
	for (const nn::Tensor &t : trained->tensors())
		if (t.name != "sad.floor") {
			ASSERT_TRUE(old.add(t.name, t.dtype, t.shape, std::span<const std::byte>(t.data)));
		}
	const std::vector<float> ones(fit::kNumExpressions, 1.0f);
	ASSERT_TRUE(old.add("sad.floor", nn::DType::F32, { fit::kNumExpressions }, std::span<const float>(ones)));
	ASSERT_TRUE(old.writeFile(dir / "old.mcm"));
	const auto r = runProcess({ binPath("moodcam-train"), "--merge", dir / "old.mcm", "--out", dir / "merged.mcm" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	auto merged = nn::ModelFile::readFile(dir / "merged.mcm");
	ASSERT_TRUE(merged) << merged.status().message();
	EXPECT_EQ(floorOf(*merged, "sad"), expect(Expression::Sad));
	EXPECT_EQ(merged->tensors().size(), trained->tensors().size());
	for (const nn::Tensor &t : trained->tensors()) {
		const nn::Tensor *m = merged->find(t.name);
		ASSERT_NE(m, nullptr) << t.name;
		EXPECT_TRUE(m->data == t.data) << t.name;
	}
}

TEST(MoodcamTrainCli, IsDeterministicForASeed)
{
	test::TempDir a, b;
	ASSERT_EQ(runProcess(quick(a)).exitCode, 0);
	ASSERT_EQ(runProcess(quick(b)).exitCode, 0);
	EXPECT_EQ(test::readFile(a / "maps.mcm"), test::readFile(b / "maps.mcm"));
	auto other = quick(b);
	other.insert(other.end(), { "--seed", "9" });
	ASSERT_EQ(runProcess(other).exitCode, 0);
	EXPECT_NE(test::readFile(a / "maps.mcm"), test::readFile(b / "maps.mcm"));
}

// --logit-skip gives generators that carry the skip flag, and only them; the box loads them, and at
// the start of training (40 steps of an N(0, 0.01) start) they are near the identity.
TEST(MoodcamTrainCli, LogitSkipGeneratorsStartNearTheIdentity)
{
	test::TempDir dir;
	auto args = quick(dir);
	args.insert(args.end(), { "--targets", "happy", "--logit-skip", "--neutral-asymmetry", "1" });
	const auto r = runProcess(args);
	ASSERT_EQ(r.exitCode, 0) << r.err;
	auto file = nn::ModelFile::readFile(dir / "maps.mcm");
	ASSERT_TRUE(file) << file.status().message();
	EXPECT_NE(file->find("happy.g.logit_skip"), nullptr);
	EXPECT_NE(file->find("happy.f.logit_skip"), nullptr);
	EXPECT_EQ(file->find("happy.dy.logit_skip"), nullptr);
	auto g = nn::MlpS8::load(*file, "happy.g", 53, 53, nn::referenceKernels());
	ASSERT_TRUE(g) << g.status().message();
	ASSERT_TRUE(g->logitSkip());
	float in[53], out[53];
	for (int i = 0; i < 53; ++i)
		in[i] = 0.02f + 0.9f * static_cast<float>(i) / 52.0f;
	g->run(in, out);
	float worst = 0.0f;
	for (int i = 0; i < 53; ++i)
		worst = std::max(worst, std::fabs(out[i] - in[i]));
	EXPECT_LT(worst, 0.1f);
	const auto bad = runProcess({ binPath("moodcam-train"), "--neutral-asymmetry", "1.5" });
	EXPECT_EQ(bad.exitCode, 2);
	EXPECT_NE(bad.err.find("--neutral-asymmetry must be a number in 0"), std::string::npos) << bad.err;
}

// A maker's own recordings: moodcam-track CSV files labelled by domain.
TEST(MoodcamTrainCli, TrainsOnTrackedCsvFiles)
{
	test::TempDir dir;
	auto synth = train::ExpressionSynth::create(train::ictShapeNames());
	ASSERT_TRUE(synth);
	const auto writeCsv = [&](const std::string &path, Expression domain) {
		std::ofstream out(path);
		out << "time_s,face,yaw_deg,pitch_deg,roll_deg,tx_cm,ty_cm,tz_cm,focal_px";
		for (const std::string &n : train::ictShapeNames())
			out << "," << n;
		out << ",reprojection_px\n";
		const auto seq = synth->generate(domain, 50, 77);
		for (std::size_t t = 0; t < seq.frames.size(); ++t) {
			out << t / 30.0 << ",1,0,0,0,0,0,60,900";
			for (int j = 0; j < fit::kNumExpressions; ++j)
				out << "," << seq.frames[t](j);
			out << ",1.1\n";
		}
	};
	writeCsv(dir / "neutral.csv", Expression::Neutral);
	writeCsv(dir / "angry.csv", Expression::Angry);
	auto args = quick(dir);
	args.insert(args.end(), { "--no-synthetic", "--targets", "angry", "--data", "neutral=" + (dir / "neutral.csv"), "--data",
				  "angry=" + (dir / "angry.csv") });
	const auto r = runProcess(args);
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.out.find("angry: 100 neutral and 100 angry samples"), std::string::npos) << r.out;

	args = quick(dir);
	args.insert(args.end(), { "--no-synthetic", "--targets", "angry", "--data", "neutral=" + (dir / "missing.csv") });
	const auto missing = runProcess(args);
	EXPECT_EQ(missing.exitCode, 1);
	EXPECT_NE(missing.err.find("missing.csv"), std::string::npos) << missing.err;
}

TEST(MoodcamTrainCli, RefusesBadArguments)
{
	const auto unknown = runProcess({ binPath("moodcam-train"), "--targets", "smug" });
	EXPECT_EQ(unknown.exitCode, 2);
	EXPECT_NE(unknown.err.find("unknown expression 'smug'"), std::string::npos) << unknown.err;
	const auto neutral = runProcess({ binPath("moodcam-train"), "--targets", "neutral" });
	EXPECT_EQ(neutral.exitCode, 2);
	EXPECT_NE(neutral.err.find("neutral is the source"), std::string::npos);
	const auto steps = runProcess({ binPath("moodcam-train"), "--steps", "-3" });
	EXPECT_EQ(steps.exitCode, 2);
	EXPECT_NE(steps.err.find("--steps must be a whole number"), std::string::npos) << steps.err;
	const auto noData = runProcess({ binPath("moodcam-train"), "--no-synthetic" });
	EXPECT_EQ(noData.exitCode, 1);
	EXPECT_NE(noData.err.find("no training data for neutral"), std::string::npos) << noData.err;
}

} // namespace
} // namespace moodcam
