// moodcam-track end to end: the fit of a photo and of a video as CSV, overlays, clear errors.
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace moodcam::test;

namespace {

const std::string kAstronaut = MOODCAM_ASSET_DIR "/astronaut.png";
const std::string kClip = MOODCAM_ASSET_DIR "/demo/astronaut.mp4";

using Table = std::vector<std::vector<std::string>>;

Table readCsv(const std::string &path)
{
	Table rows;
	std::ifstream in(path);
	std::string line;
	while (std::getline(in, line)) {
		std::vector<std::string> cells;
		std::stringstream ss(line);
		std::string cell;
		while (std::getline(ss, cell, ','))
			cells.push_back(cell);
		if (!line.empty() && line.back() == ',')
			cells.emplace_back();
		rows.push_back(cells);
	}
	return rows;
}

int column(const Table &t, const std::string &name)
{
	for (std::size_t i = 0; i < t[0].size(); ++i)
		if (t[0][i] == name)
			return static_cast<int>(i);
	return -1;
}

class TrackCli : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (!std::filesystem::exists(MOODCAM_MODEL_DIR "/landmarks.mcm") ||
		    !std::filesystem::exists(MOODCAM_MODEL_DIR "/face_model.mcm") || !std::filesystem::exists(kAstronaut))
			GTEST_SKIP() << "needs the converted models (native build) and the astronaut photo (tools/setup.sh)";
	}
	static ProcessResult run(std::vector<std::string> args)
	{
		args.insert(args.begin(), { binPath("moodcam-track"), "--model", MOODCAM_MODEL_DIR "/landmarks.mcm", "--face-model",
					    MOODCAM_MODEL_DIR "/face_model.mcm" });
		return runProcess(args);
	}
	TempDir dir_;
};

// Inter-ocular distance of the photo's face, from moodcam-landmarks.
double eyeDistance(const std::string &image)
{
	const ProcessResult r = runProcess({ binPath("moodcam-landmarks"), "--model", MOODCAM_MODEL_DIR "/landmarks.mcm", image });
	EXPECT_EQ(r.exitCode, 0) << r.err;
	const auto at = r.out.find("\"landmarks\": [");
	if (at == std::string::npos)
		return 0.0;
	std::stringstream ss(r.out.substr(at + 14));
	double x[68], y[68];
	char c;
	for (int i = 0; i < 68; ++i)
		ss >> c >> x[i] >> c >> y[i] >> c >> c; // "[x, y]" then ","
	double rx = 0, ry = 0, lx = 0, ly = 0;
	for (int i = 36; i < 42; ++i)
		rx += x[i] / 6, ry += y[i] / 6, lx += x[i + 6] / 6, ly += y[i + 6] / 6;
	return std::hypot(lx - rx, ly - ry);
}

TEST_F(TrackCli, PhotoReprojectsWithinTwoPercentOfTheEyeDistance)
{
	const ProcessResult r = run({ kAstronaut, "--out", dir_ / "a.csv", "--draw", dir_ / "a.png" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	const Table t = readCsv(dir_ / "a.csv");
	ASSERT_EQ(t.size(), 2u);
	ASSERT_EQ(t[0].size(), 2u + 7u + 53u + 1u);
	EXPECT_EQ(t[0][column(t, "jawOpen")], "jawOpen");
	EXPECT_GE(column(t, "mouthSmile_L"), 0);
	EXPECT_EQ(t[1][column(t, "face")], "1");
	const double iod = eyeDistance(kAstronaut);
	ASSERT_GT(iod, 20.0);
	const double error = std::stod(t[1][column(t, "reprojection_px")]);
	std::printf("astronaut: mean reprojection %.3f px = %.2f%% of the eye distance %.1f px\n", error, 100.0 * error / iod, iod);
	EXPECT_LE(error, 0.02 * iod);
	// Frontal enough, upright: the photo's head is turned only slightly.
	EXPECT_LT(std::fabs(std::stod(t[1][column(t, "yaw_deg")])), 20.0);
	EXPECT_LT(std::fabs(std::stod(t[1][column(t, "roll_deg")])), 10.0);
	// The overlay is the photo with the mesh drawn over the face only.
	const cv::Mat in = cv::imread(kAstronaut), out = cv::imread(dir_ / "a.png");
	ASSERT_EQ(in.size(), out.size());
	cv::Mat diff;
	cv::absdiff(in, out, diff);
	EXPECT_GT(cv::sum(diff(cv::Rect(170, 60, 110, 120)))[1], 1e5); // the face
	EXPECT_EQ(cv::sum(diff(cv::Rect(0, 400, 100, 100)))[1], 0.0); // the flag and suit
}

TEST_F(TrackCli, VideoGivesOneRowPerFrame)
{
	if (!std::filesystem::exists(kClip))
		GTEST_SKIP() << kClip << " missing (tools/setup.sh)";
	const ProcessResult r = run({ kClip, "--out", dir_ / "v.csv", "--frames", "40" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	const Table t = readCsv(dir_ / "v.csv");
	ASSERT_EQ(t.size(), 41u);
	int fitted = 0;
	for (std::size_t i = 1; i < t.size(); ++i) {
		ASSERT_EQ(t[i].size(), t[0].size()) << "row " << i;
		EXPECT_NEAR(std::stod(t[i][0]), (i - 1) / 30.0, 1e-3);
		if (t[i][column(t, "face")] == "1") {
			++fitted;
			for (std::size_t c = 9; c + 1 < t[i].size(); ++c) {
				const double w = std::stod(t[i][c]);
				EXPECT_GE(w, 0.0);
				EXPECT_LE(w, 1.0);
			}
		}
	}
	EXPECT_GE(fitted, 38);
}

TEST_F(TrackCli, BadInputsAreNamed)
{
	ProcessResult r = run({ dir_ / "missing.png", "--out", dir_ / "x.csv" });
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
	std::ofstream(dir_ / "bad.mcm") << "not a model";
	r = runProcess({ binPath("moodcam-track"), "--model", MOODCAM_MODEL_DIR "/landmarks.mcm", "--face-model", dir_ / "bad.mcm",
			 kAstronaut, "--out", dir_ / "x.csv" });
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_NE(r.err.find("bad.mcm"), std::string::npos) << r.err;
	r = run({ kAstronaut, "--out", dir_ / "x.csv", "--bogus" });
	EXPECT_EQ(r.exitCode, 2);
	r = run({ kAstronaut });
	EXPECT_EQ(r.exitCode, 2); // --out is required
	r = run({ kAstronaut, "--out", dir_ / "x.csv", "--frames", "0" });
	EXPECT_EQ(r.exitCode, 2);
}

} // namespace
