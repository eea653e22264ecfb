// moodcam-landmarks end to end: JSON per image, overlays, and clear answers for bad images.
#include "core/nn/model_file.hpp"
#include "tests/support/cv_images.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>

using namespace moodcam::test;

namespace {

const std::string kAstronaut = MOODCAM_ASSET_DIR "/astronaut.png";

class LandmarksCli : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (!std::filesystem::exists(MOODCAM_MODEL_DIR "/landmarks.mcm") || !std::filesystem::exists(kAstronaut))
			GTEST_SKIP() << "needs the converted model (native build) and the astronaut photo (tools/setup.sh)";
	}
	static ProcessResult run(std::vector<std::string> args)
	{
		args.insert(args.begin(), { binPath("moodcam-landmarks"), "--model", MOODCAM_MODEL_DIR "/landmarks.mcm" });
		return runProcess(args);
	}
	static int count(const std::string &s, const std::string &what)
	{
		int n = 0;
		for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1))
			++n;
		return n;
	}
};

TEST_F(LandmarksCli, AstronautHas68LandmarksInsideHerBox)
{
	const ProcessResult r = run({ kAstronaut });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	ASSERT_EQ(count(r.out, "\n"), 1);
	EXPECT_EQ(r.out.rfind("{\"image\": \"" + kAstronaut + "\", \"face\": true, \"box\": [", 0), 0u) << r.out;
	const auto lm = r.out.find("\"landmarks\": [");
	ASSERT_NE(lm, std::string::npos);
	EXPECT_EQ(count(r.out.substr(lm), "], ["), 67); // 68 pairs
	float x, y, w, h, c;
	ASSERT_EQ(std::sscanf(r.out.c_str() + r.out.find("\"box\": [") + 8, "%f, %f, %f, %f", &x, &y, &w, &h), 4);
	// Her face in the 512×512 photo: about x 180–265, y 85–170.
	EXPECT_NEAR(x + w / 2, 222, 15);
	EXPECT_NEAR(y + h / 2, 127, 15);
	EXPECT_NEAR(w, 85, 20);
	ASSERT_EQ(std::sscanf(r.out.c_str() + r.out.find("\"confidence\": ") + 14, "%f", &c), 1);
	EXPECT_GT(c, 0.9f);
}

TEST_F(LandmarksCli, DrawsAnOverlayPerImage)
{
	TempDir dir;
	const ProcessResult r = run({ "--draw", dir / "o.png", kAstronaut, kAstronaut });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_EQ(count(r.out, "\"face\": true"), 2);
	const cv::Mat in = cv::imread(kAstronaut), out = cv::imread(dir / "o-1.png");
	ASSERT_EQ(out.size(), in.size());
	EXPECT_GT(cv::norm(in, out, cv::NORM_L1), 1000.0); // something was drawn
	EXPECT_TRUE(std::filesystem::exists(dir / "o-2.png"));
}

TEST_F(LandmarksCli, FacelessTinyAndGreyImages)
{
	TempDir dir;
	cv::imwrite(dir / "noise.png", noiseImage(320, 240, 5));
	cv::imwrite(dir / "one.png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(9, 9, 9)));
	cv::Mat grey;
	cv::cvtColor(cv::imread(kAstronaut), grey, cv::COLOR_BGR2GRAY);
	cv::imwrite(dir / "grey.png", grey);
	const ProcessResult r = run({ dir / "noise.png", dir / "one.png", dir / "grey.png" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.out.find("{\"image\": \"" + (dir / "noise.png") + "\", \"face\": false}\n"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("{\"image\": \"" + (dir / "one.png") + "\", \"face\": false}\n"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("{\"image\": \"" + (dir / "grey.png") + "\", \"face\": true"), std::string::npos) << r.out;
}

// A PNG whose header claims 200000 × 200000 pixels (with a valid CRC): refused, not allocated.
void writeHugePng(const std::string &path)
{
	std::vector<uchar> png;
	cv::imencode(".png", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)), png);
	auto put32 = [&](std::size_t at, std::uint32_t v) {
		for (int i = 0; i < 4; ++i)
			png[at + i] = static_cast<uchar>(v >> (24 - 8 * i));
	};
	put32(16, 200000), put32(20, 200000); // IHDR width, height
	put32(29, moodcam::nn::crc32(std::as_bytes(std::span(png.data() + 12, 17))));
	std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char *>(png.data()), static_cast<std::streamsize>(png.size()));
}

TEST_F(LandmarksCli, UnreadableImagesAreClearErrors)
{
	TempDir dir;
	std::ofstream(dir / "empty.png").close();
	writeHugePng(dir / "huge.png");
	const ProcessResult r = run({ dir / "empty.png", dir / "huge.png", dir / "missing.jpg", kAstronaut });
	EXPECT_EQ(r.exitCode, 1);
	EXPECT_EQ(r.signal, 0);
	for (const char *name : { "empty.png", "huge.png", "missing.jpg" }) {
		EXPECT_NE(r.err.find("moodcam-landmarks: error: '" + (dir / name) + "': cannot read the image"), std::string::npos)
			<< r.err;
		EXPECT_NE(r.out.find("{\"image\": \"" + (dir / name) + "\", \"face\": false, \"error\": "), std::string::npos) << r.out;
	}
	EXPECT_EQ(count(r.out, "\"face\": true"), 1); // the good image after the bad ones still runs
}

TEST_F(LandmarksCli, MissingModelAndUsage)
{
	const ProcessResult m = runProcess({ binPath("moodcam-landmarks"), "--model", "/nonexistent/l.mcm", kAstronaut });
	EXPECT_EQ(m.exitCode, 1);
	EXPECT_NE(m.err.find("model '/nonexistent/l.mcm': cannot open"), std::string::npos) << m.err;
	EXPECT_EQ(runProcess({ binPath("moodcam-landmarks") }).exitCode, 2);
	EXPECT_EQ(runProcess({ binPath("moodcam-landmarks"), "--bogus", kAstronaut }).exitCode, 2);
	const ProcessResult h = runProcess({ binPath("moodcam-landmarks"), "--help" });
	EXPECT_EQ(h.exitCode, 0);
	EXPECT_NE(h.out.find("usage: moodcam-landmarks"), std::string::npos);
}

} // namespace
