// The whole transform end to end on the demo clip: the firmware writes input and output side by
// side, and the landmark stage, run on both halves, says the mouth opened as the user's did and
// nothing outside the face changed.
#include "core/base/image.hpp"
#include "core/fit/face_model.hpp"
#include "core/nn/model_file.hpp"
#include "firmware/face_models.hpp"
#include "tests/support/cv_images.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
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
constexpr std::size_t kFadeFrames = 15; // longer than config/moodcam.toml's 300 ms fade at 30 fps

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

// Correlation of two series of the same length.
double correlationOf(const std::vector<double> &a, const std::vector<double> &b)
{
	double ma = 0.0, mb = 0.0;
	for (std::size_t k = 0; k < a.size(); ++k)
		ma += a[k] / a.size(), mb += b[k] / a.size();
	double sxy = 0.0, sxx = 0.0, syy = 0.0;
	for (std::size_t k = 0; k < a.size(); ++k) {
		sxy += (a[k] - ma) * (b[k] - mb);
		sxx += (a[k] - ma) * (a[k] - ma), syy += (b[k] - mb) * (b[k] - mb);
	}
	return sxy / std::sqrt(sxx * syy + 1e-30);
}

// The mouth's inner opening (mean of the gaps 61/67, 62/66, 63/65) of the tracked weights and of v*
// in the face model's geometry, as a share of its inter-ocular distance, per composited trace row,
// and the frame number of each.
void traceOpenings(const fit::FaceModel &model, const std::string &trace, std::vector<double> &tracked, std::vector<double> &mapped,
		   std::vector<int> &frames)
{
	std::ifstream in(trace);
	std::string line;
	ASSERT_TRUE(std::getline(in, line)) << trace;
	std::vector<std::string> header;
	for (std::stringstream ss(line); std::getline(ss, line, ',');)
		header.push_back(line);
	const auto column = [&](const std::string &name) {
		const auto at = std::find(header.begin(), header.end(), name);
		EXPECT_NE(at, header.end()) << name;
		return static_cast<std::size_t>(at - header.begin());
	};
	const auto eye = [&](int first) {
		Eigen::Vector3f c = Eigen::Vector3f::Zero();
		for (int i = first; i < first + 6; ++i)
			c += model.neutral[model.landmarkVertices[i]] / 6.0f;
		return c;
	};
	const double iod = (eye(36) - eye(42)).norm();
	const int pairs[3][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 } };
	std::vector<double> perWeight(fit::kNumExpressions, 0.0);
	std::vector<std::size_t> own(fit::kNumExpressions), target(fit::kNumExpressions);
	for (int j = 0; j < fit::kNumExpressions; ++j) {
		for (const auto &p : pairs)
			perWeight[j] += (model.expressionDelta(j, model.landmarkVertices[p[0]]).y() -
					 model.expressionDelta(j, model.landmarkVertices[p[1]]).y()) /
					(3.0 * iod);
		own[j] = column(model.expressionNames[j]);
		target[j] = column("mapped_" + model.expressionNames[j]);
	}
	const std::size_t reason = column("reason"), frame = column("frame");
	while (std::getline(in, line)) {
		std::vector<std::string> f;
		for (std::stringstream ss(line); std::getline(ss, line, ',');)
			f.push_back(line);
		ASSERT_EQ(f.size(), header.size());
		if (f[reason] != "composited")
			continue;
		double a = 0.0, b = 0.0;
		for (int j = 0; j < fit::kNumExpressions; ++j)
			a += perWeight[j] * std::stod(f[own[j]]), b += perWeight[j] * std::stod(f[target[j]]);
		tracked.push_back(a);
		mapped.push_back(b);
		frames.push_back(std::stoi(f[frame]));
	}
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
	auto modelFile = nn::ModelFile::readFile(MOODCAM_MODEL_DIR "/face_model.mcm");
	ASSERT_TRUE(modelFile) << modelFile.status().message();
	auto model = fit::FaceModel::load(*modelFile);
	ASSERT_TRUE(model) << model.status().message();
	for (const char *expression : { "happy", "sad", "angry", "surprised" }) {
		SCOPED_TRACE(expression);
		TempDir dir;
		const ProcessResult r =
			runProcess({ binPath("moodcam"), "--config", MOODCAM_SOURCE_DIR "/config/moodcam.toml", "--model-dir",
				     MOODCAM_MODEL_DIR, "--input", kDemo, "--frames", std::to_string(kFrames), "--expression", expression,
				     "--side-by-side", "--output", dir / "%06d.png", "--stats", "--trace", dir / "trace.csv" });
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
		// The same in the geometry the compositor is given: v* against the tracked weights.
		std::vector<double> tracked, mapped;
		std::vector<int> compositedFrames;
		traceOpenings(*model, dir / "trace.csv", tracked, mapped, compositedFrames);
		ASSERT_GE(tracked.size(), static_cast<std::size_t>(kFrames / 2));
		// On the output, the frames with the whole effect: composited, past the fade-in (300 ms).
		// The calibration's original frames and the fade would add a step no speech made.
		std::vector<double> fullIn, fullOut;
		for (std::size_t k = kFadeFrames; k < compositedFrames.size(); ++k)
			if (compositedFrames[k] >= 0 && compositedFrames[k] < static_cast<int>(openIn.size())) {
				fullIn.push_back(openIn[static_cast<std::size_t>(compositedFrames[k])]);
				fullOut.push_back(openOut[static_cast<std::size_t>(compositedFrames[k])]);
			}
		ASSERT_GE(fullIn.size(), static_cast<std::size_t>(kFrames / 3));
		double diff = 0.0;
		for (std::size_t k = 0; k < fullIn.size(); ++k)
			diff += (fullOut[k] - fullIn[k]) / static_cast<double>(fullIn.size());
		const double correlation = correlationOf(fullIn, fullOut);
		std::printf("%s: inner-lip opening, output minus input: mean %.2f %% of the IOD; correlation %.3f over %zu frames\n",
			    expression, 100.0 * diff, correlation, fullIn.size());
		double geometricDiff = 0.0;
		for (std::size_t k = 0; k < tracked.size(); ++k)
			geometricDiff += (mapped[k] - tracked[k]) / tracked.size();
		const double geometricCorrelation = correlationOf(tracked, mapped);
		std::printf(
			"%s: inner-lip opening of v* minus the tracked one: mean %.2f %% of the IOD; correlation %.3f over %zu frames\n",
			expression, 100.0 * geometricDiff, geometricCorrelation, tracked.size());
		EXPECT_GE(changedFrames, kFrames / 2);
		// The lips keep the speech: the opening follows the user's; the mouth corners are free.
		// In the geometry every target holds it exactly, speech on top of the target's own opening.
		EXPECT_GE(geometricCorrelation, 0.99) << "v*'s inner-lip opening against the tracked one";
		// Angry and surprised open the mouth by their own amount (a snarl, a dropped jaw; their floors)
		// and show the drawn interior: the mean difference is that opening, not the speech's. The
		// speech still moves the drawn mouth, which the network reads less surely than real lips.
		const bool opensTheMouth = std::string(expression) == "angry" || std::string(expression) == "surprised";
		if (opensTheMouth) {
			EXPECT_GE(geometricDiff, 0.05) << "the target opens the mouth";
			EXPECT_GE(diff, -0.01) << "the target never closes the mouth";
			EXPECT_GE(correlation, 0.8) << "inner-lip opening of the output against the input's";
		} else {
			EXPECT_LE(std::fabs(geometricDiff), 0.03) << "v*'s inner-lip opening, minus the tracked one, mean over frames";
			EXPECT_GE(correlation, 0.9) << "inner-lip opening of the output against the input's";
			EXPECT_LE(std::fabs(diff), 0.03) << "inner-lip opening, output minus input, mean over frames";
		}
		EXPECT_GE(psnrWorst, 40.0) << "outside the face box the output is the input";
	}
}
