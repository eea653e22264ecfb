// moodcam-demo-clip end to end: a talking clip of the astronaut with its truth table, and clear errors.
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace moodcam::test;

namespace {

const std::string kAstronaut = MOODCAM_ASSET_DIR "/astronaut.png";
const std::string kModelDir = MOODCAM_MODEL_DIR;
const std::string kDetector = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";
constexpr int kFrames = 30;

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

double cell(const Table &t, int frame, const std::string &name) { return std::stod(t[frame + 1][column(t, name)]); }

// Bounding box of the lip landmarks 48..67 of these frames, grown by `margin` px.
cv::Rect lipBox(const Table &t, std::initializer_list<int> frames, int margin)
{
	double minX = 1e9, minY = 1e9, maxX = -1e9, maxY = -1e9;
	for (int f : frames)
		for (int l = 48; l <= 67; ++l) {
			const double x = cell(t, f, "lip_" + std::to_string(l) + "_x"), y = cell(t, f, "lip_" + std::to_string(l) + "_y");
			minX = std::min(minX, x), maxX = std::max(maxX, x), minY = std::min(minY, y), maxY = std::max(maxY, y);
		}
	return cv::Rect(cv::Point(static_cast<int>(minX) - margin, static_cast<int>(minY) - margin),
			cv::Point(static_cast<int>(maxX) + margin + 1, static_cast<int>(maxY) + margin + 1));
}

double meanAbsDiff(const cv::Mat &a, const cv::Mat &b, const cv::Rect &r)
{
	cv::Mat d;
	cv::absdiff(a(r), b(r), d);
	return cv::mean(d)[0];
}

cv::Mat grey(const cv::Mat &bgr)
{
	cv::Mat g;
	cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
	return g;
}

class DemoClip : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (!std::filesystem::exists(kModelDir + "/face_model.mcm") || !std::filesystem::exists(kModelDir + "/landmarks.mcm") ||
		    !std::filesystem::exists(kAstronaut) || !std::filesystem::exists(kDetector))
			GTEST_SKIP() << "needs the converted models (native build), the astronaut photo (tools/setup.sh) and " << kDetector;
	}
	ProcessResult run(const std::string &photo, const std::string &modelDir, std::vector<std::string> extra = {})
	{
		std::vector<std::string> args { binPath("moodcam-demo-clip"),
						"--photo",
						photo,
						"--model-dir",
						modelDir,
						"--detector",
						kDetector,
						"--out",
						dir_ / "clip.mp4",
						"--truth",
						dir_ / "clip.csv" };
		args.insert(args.end(), extra.begin(), extra.end());
		return runProcess(args);
	}
	TempDir dir_;
};

TEST_F(DemoClip, TalksAndTellsTheTruth)
{
	const ProcessResult r = run(kAstronaut, kModelDir, { "--frames", std::to_string(kFrames) });
	ASSERT_EQ(r.exitCode, 0) << r.err;

	std::vector<cv::Mat> frames;
	cv::VideoCapture video(dir_ / "clip.mp4");
	ASSERT_TRUE(video.isOpened());
	for (cv::Mat f; video.read(f) && !f.empty();) {
		EXPECT_EQ(f.cols, 1280);
		EXPECT_EQ(f.rows, 720);
		frames.push_back(f.clone());
	}
	ASSERT_EQ(frames.size(), static_cast<std::size_t>(kFrames));

	const Table t = readCsv(dir_ / "clip.csv");
	ASSERT_EQ(t.size(), kFrames + 1u);
	ASSERT_EQ(t[0].size(), 2u + 53u + 40u + 1u);
	EXPECT_EQ(t[0][0], "frame");
	EXPECT_EQ(t[0][1], "time_s");
	for (const char *name : { "jawOpen", "mouthSmile_L", "eyeBlink_R", "lip_48_x", "lip_67_y", "iod_px" })
		EXPECT_GE(column(t, name), 0) << name;
	for (int f = 0; f < kFrames; ++f) {
		ASSERT_EQ(t[f + 1].size(), t[0].size()) << "row " << f;
		EXPECT_EQ(std::stoi(t[f + 1][0]), f);
		EXPECT_NEAR(cell(t, f, "time_s"), f / 30.0, 1e-3);
		for (int c = 2; c < 55; ++c) {
			EXPECT_GE(std::stod(t[f + 1][c]), 0.0);
			EXPECT_LE(std::stod(t[f + 1][c]), 1.0);
		}
	}
	const double iod = cell(t, 0, "iod_px");
	EXPECT_GT(iod, 60.0); // the face is about a third of the frame's height
	EXPECT_LT(iod, 200.0);

	// A frame whose jaw is well away from frame 0's: the lips must have moved there.
	int open = -1;
	for (int f = 1; f < kFrames && open < 0; ++f)
		if (std::fabs(cell(t, f, "jawOpen") - cell(t, 0, "jawOpen")) > 0.1)
			open = f;
	ASSERT_GE(open, 0) << "the speech never moves the jaw by 0.1 in " << kFrames << " frames";
	const cv::Rect mouth = lipBox(t, { 0, open }, 4) & cv::Rect(0, 0, 1280, 720);
	ASSERT_GT(mouth.area(), 400);

	// Undo the 2D head motion: align frame `open` to frame 0 on everything but the lower face,
	// so what is left in the mouth box is the lips and jaw alone.
	const cv::Mat g0 = grey(frames[0]), gk = grey(frames[open]);
	cv::Mat mask(g0.size(), CV_8U, cv::Scalar(255));
	const int reach = static_cast<int>(1.5 * iod);
	mask(cv::Rect(mouth.x - reach, mouth.y - reach, mouth.width + 2 * reach, mouth.height + 2 * reach) & cv::Rect(0, 0, 1280, 720)) = 0;
	cv::Mat warp = cv::Mat::eye(2, 3, CV_32F);
	cv::findTransformECC(g0, gk, warp, cv::MOTION_EUCLIDEAN,
			     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5), mask, 5);
	cv::Mat aligned;
	cv::warpAffine(gk, aligned, warp, g0.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);

	const double lips = meanAbsDiff(g0, aligned, mouth);
	// The model shuttle on the right: far from the face, sharp, so it shows any change but the motion.
	const cv::Rect shuttle(920, 300, 160, 240);
	const double still = meanAbsDiff(g0, aligned, shuttle);
	std::printf("frame %d (jawOpen %.2f vs %.2f): mouth box %dx%d differs by %.2f grey levels, the shuttle by %.2f (before "
		    "alignment %.2f)\n",
		    open, cell(t, open, "jawOpen"), cell(t, 0, "jawOpen"), mouth.width, mouth.height, lips, still,
		    meanAbsDiff(g0, gk, shuttle));
	EXPECT_GT(lips, 8.0);
	EXPECT_LT(still, 3.0);
}

TEST_F(DemoClip, BadInputsAreNamed)
{
	ProcessResult r = run(dir_ / "missing.png", kModelDir);
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_NE(r.err.find(dir_ / "missing.png"), std::string::npos) << r.err;

	r = run(kAstronaut, dir_ / "no-models");
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_NE(r.err.find("no-models"), std::string::npos) << r.err;

	// A photo without a face: the detector finds nothing in a flat grey picture.
	const cv::Mat flat(512, 512, CV_8UC3, cv::Scalar(128, 128, 128));
	ASSERT_TRUE(cv::imwrite(dir_ / "grey.png", flat));
	r = run(dir_ / "grey.png", kModelDir, { "--frames", "2" });
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_NE(r.err.find("no face"), std::string::npos) << r.err;

	r = runProcess({ binPath("moodcam-demo-clip"), "--photo", kAstronaut });
	EXPECT_EQ(r.exitCode, 2); // --out and the rest are required
	r = run(kAstronaut, kModelDir, { "--frames", "0" });
	EXPECT_EQ(r.exitCode, 2);
	r = run(kAstronaut, kModelDir, { "--bogus", "1" });
	EXPECT_EQ(r.exitCode, 2);
}

} // namespace
