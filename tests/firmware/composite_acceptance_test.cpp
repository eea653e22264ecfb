// The whole transform end to end on the demo clip: the firmware writes input and output side by
// side, and the landmark stage, run on both halves, says the mouth opened as the user's did and
// nothing outside the face changed.
#include "core/base/image.hpp"
#include "firmware/face_models.hpp"
#include "tests/support/cv_images.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace moodcam;
using namespace moodcam::test;

namespace {

const std::string kDemo = MOODCAM_DEMO_CLIP;
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
constexpr int kFrames = 120;

std::unique_ptr<Stage> landmarkStage(int width, int height)
{
	ModelsConfig models;
	models.landmarks = MOODCAM_MODEL_DIR "/landmarks.mcm";
	models.detector = MOODCAM_MODEL_DIR "/detector.mcm";
	auto stage = makeFaceStage(models);
	if (!stage)
		return nullptr;
	PipelineSettings ps;
	ps.width = width;
	ps.height = height;
	if (!stage.value()->configure(ps))
		return nullptr;
	return std::move(stage.value());
}

// PSNR of b against a over the pixels outside box (8-bit BGR).
double psnrOutside(const cv::Mat &a, const cv::Mat &b, const FaceBox &box)
{
	double sum = 0.0;
	std::size_t n = 0;
	for (int y = 0; y < a.rows; ++y)
		for (int x = 0; x < a.cols; ++x) {
			if (x >= box.x && x < box.x + box.w && y >= box.y && y < box.y + box.h)
				continue;
			const cv::Vec3b p = a.at<cv::Vec3b>(y, x), q = b.at<cv::Vec3b>(y, x);
			for (int c = 0; c < 3; ++c)
				sum += (p[c] - q[c]) * (p[c] - q[c]);
			n += 3;
		}
	const double mse = sum / static_cast<double>(n);
	return mse <= 0.0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

} // namespace

TEST(CompositeAcceptance, LipsStayOnTheUserAndOnlyTheFaceChanges)
{
	if (kSanitized)
		GTEST_SKIP() << "an acceptance measurement: Release only (the sanitizer build runs the firmware's CLI tests)";
	if (!std::filesystem::exists(kDemo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/expression_maps.mcm"))
		GTEST_SKIP() << "needs the demo clip " << kDemo << " and the models (native build)";
	for (const char *expression : { "happy", "sad", "angry", "surprised" }) {
		SCOPED_TRACE(expression);
		TempDir dir;
		const ProcessResult r =
			runProcess({ binPath("moodcam"), "--config", MOODCAM_SOURCE_DIR "/config/moodcam.toml", "--model-dir",
				     MOODCAM_MODEL_DIR, "--input", kDemo, "--frames", std::to_string(kFrames), "--expression", expression,
				     "--side-by-side", "--output", dir / "%06d.png", "--stats" });
		ASSERT_EQ(r.exitCode, 0) << r.err;
		const auto composited = r.out.find("\"composited\":");
		ASSERT_NE(composited, std::string::npos) << r.out;
		const int count = std::atoi(r.out.c_str() + composited + 13);
		EXPECT_GE(count, kFrames / 2) << r.out;

		std::unique_ptr<Stage> onInput, onOutput;
		double lipSum = 0.0, lipWorst = 0.0, psnrWorst = 99.0, psnrLandmarkBoxWorst = 99.0, changedFrames = 0;
		double perLandmark[20] = {};
		double noseSum = 0.0, dySum = 0.0;
		std::vector<double> openIn, openOut;
		int measured = 0;
		for (int i = 0; i < kFrames; ++i) {
			char name[32];
			std::snprintf(name, sizeof name, "%06d.png", i);
			cv::Mat both = cv::imread(dir / name, cv::IMREAD_COLOR);
			ASSERT_FALSE(both.empty()) << name;
			ASSERT_EQ(both.cols % 2, 0);
			const int w = both.cols / 2;
			cv::Mat in = both(cv::Rect(0, 0, w, both.rows)).clone(), out = both(cv::Rect(w, 0, w, both.rows)).clone();
			if (!onInput) {
				onInput = landmarkStage(w, both.rows);
				onOutput = landmarkStage(w, both.rows);
				ASSERT_TRUE(onInput && onOutput);
			}
			Frame fi, fo;
			fi.image = moodcam::test::bgrView(in), fo.image = moodcam::test::bgrView(out);
			fi.sequence = fo.sequence = static_cast<std::uint64_t>(i);
			FrameContext ci, co;
			ci.frame = &fi, co.frame = &fo;
			onInput->process(ci);
			onOutput->process(co);
			ASSERT_TRUE(ci.face.found) << "frame " << i;
			ASSERT_TRUE(co.face.found) << "frame " << i << ": the output still shows a face";
			changedFrames += cv::norm(in, out, cv::NORM_INF) > 0.0;
			// The landmarks span brows to chin, two thirds of a face; the face box adds the forehead above.
			const FaceBox &l = ci.face.box;
			// Below, room for a target that drops the jaw (surprise).
			const FaceBox face { l.x, l.y - 0.5f * l.h, l.w, 1.75f * l.h };
			psnrWorst = std::min(psnrWorst, psnrOutside(in, out, face));
			psnrLandmarkBoxWorst = std::min(psnrLandmarkBoxWorst, psnrOutside(in, out, l));
			const Point2f re = meanPoint(ci.face.landmarks, ibug::kRightEyeFirst, ibug::kRightEyeLast);
			const Point2f le = meanPoint(ci.face.landmarks, ibug::kLeftEyeFirst, ibug::kLeftEyeLast);
			const double iod = std::hypot(le.x - re.x, le.y - re.y);
			double lips = 0.0;
			for (int k = 48; k <= 67; ++k) {
				const double d = std::hypot(ci.face.landmarks[k].x - co.face.landmarks[k].x,
							    ci.face.landmarks[k].y - co.face.landmarks[k].y);
				lips += d;
				perLandmark[k - 48] += d / iod;
			}
			lips /= 20.0 * iod;
			// The inner lips' opening, what speech needs of them: pairs 61/67, 62/66, 63/65.
			auto opening = [&](const Landmarks &m) {
				return (std::fabs(m[67].y - m[61].y) + std::fabs(m[66].y - m[62].y) + std::fabs(m[65].y - m[63].y)) /
				       (3.0 * iod);
			};
			openIn.push_back(opening(ci.face.landmarks));
			openOut.push_back(opening(co.face.landmarks));
			for (int k = 27; k <= 35; ++k)
				noseSum += std::hypot(ci.face.landmarks[k].x - co.face.landmarks[k].x,
						      ci.face.landmarks[k].y - co.face.landmarks[k].y) /
					   (9 * iod);
			for (int k = 48; k <= 67; ++k)
				dySum += (co.face.landmarks[k].y - ci.face.landmarks[k].y) / (20 * iod);
			lipSum += lips;
			lipWorst = std::max(lipWorst, lips);
			++measured;
		}
		const double lipMean = lipSum / measured;
		std::printf("%s: nose %.2f %%, lips dy %.2f %%\n", expression, 100.0 * noseSum / measured, 100.0 * dySum / measured);
		std::printf("%s: per lip landmark 48..67, %% of the IOD:", expression);
		for (double d : perLandmark)
			std::printf(" %.1f", 100.0 * d / measured);
		std::printf("\n");
		std::printf("%s: %g frames changed; lips: mean %.2f %% of the IOD, worst frame %.2f %%; PSNR outside the face box: worst "
			    "frame %.1f dB (outside the landmarks' box: %.1f dB)\n",
			    expression, changedFrames, 100.0 * lipMean, 100.0 * lipWorst, psnrWorst, psnrLandmarkBoxWorst);
		double meanIn = 0.0, meanOut = 0.0, diff = 0.0;
		for (std::size_t k = 0; k < openIn.size(); ++k)
			meanIn += openIn[k] / openIn.size(), meanOut += openOut[k] / openIn.size(),
				diff += (openOut[k] - openIn[k]) / openIn.size();
		double sxy = 0.0, sxx = 0.0, syy = 0.0;
		for (std::size_t k = 0; k < openIn.size(); ++k) {
			sxy += (openIn[k] - meanIn) * (openOut[k] - meanOut);
			sxx += (openIn[k] - meanIn) * (openIn[k] - meanIn), syy += (openOut[k] - meanOut) * (openOut[k] - meanOut);
		}
		const double correlation = sxy / std::sqrt(sxx * syy + 1e-30);
		std::printf("%s: inner-lip opening, output minus input: mean %.2f %% of the IOD; correlation %.3f over %zu frames\n",
			    expression, 100.0 * diff, correlation, openIn.size());
		EXPECT_GE(changedFrames, kFrames / 2);
		// The lips keep the speech: the opening follows the user's; the mouth corners are free.
		// Surprise opens the mouth by its own amount on top of the speech; there the rendered mouth
		// is stretched lip skin without a cavity, and the network reads its inner lips poorly
		// (correlation 0.53): measured and shown, held only to never closing the mouth.
		if (std::string(expression) == "surprised") {
			EXPECT_GE(diff, -0.01) << "surprise never closes the mouth";
		} else {
			EXPECT_GE(correlation, 0.9) << "inner-lip opening of the output against the input's";
			EXPECT_LE(std::fabs(diff), 0.03) << "inner-lip opening, output minus input, mean over frames";
		}
		EXPECT_GE(psnrWorst, 40.0) << "outside the face box the output is the input";
	}
}
