// The CPU reference compositor: the Laplacian blend reconstructs what it should, the face layer
// reproduces the frame when nothing changes, nothing outside the region is touched, and the eye
// openings follow the new lids.
#include "core/composite/face_layers.hpp"
#include "core/nn/model_file.hpp"
#include "core/render/spherical_harmonics.hpp"
#include "platform/vision/cpu_compositor.hpp"
#include "platform/vision/laplacian_blend.hpp"
#include "tests/support/cv_images.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace moodcam::composite {
namespace {

const std::string kFaceModel = std::string(MOODCAM_MODEL_DIR) + "/face_model.mcm";
constexpr int kW = 640, kH = 480;

TEST(LaplacianBlend, AFullMaskGivesTheDifferenceBackAndAnEmptyOneNothing)
{
	cv::RNG rng(3);
	cv::Mat layers(96, 128, CV_32FC4);
	rng.fill(layers, cv::RNG::UNIFORM, -0.5, 0.5);
	LaplacianBlender blender;
	blender.configure(128, 96, 5);
	for (float mask : { 1.0f, 0.0f }) {
		for (int y = 0; y < layers.rows; ++y)
			for (int x = 0; x < layers.cols; ++x)
				layers.at<cv::Vec4f>(y, x)[3] = mask;
		cv::Mat result(96, 128, CV_32FC3);
		blender.blend(layers, result);
		float worst = 0.0f;
		for (int y = 0; y < layers.rows; ++y)
			for (int x = 0; x < layers.cols; ++x)
				for (int c = 0; c < 3; ++c)
					worst = std::max(worst,
							 std::abs(result.at<cv::Vec3f>(y, x)[c] - mask * layers.at<cv::Vec4f>(y, x)[c]));
		EXPECT_LT(worst, 1e-5) << "mask " << mask;
	}
}

TEST(LaplacianBlend, AHardMaskEdgeBecomesAGradualOne)
{
	// D = 1 everywhere, M = 1 on the left half: the result goes from 1 to 0 over several pixels.
	cv::Mat layers(64, 128, CV_32FC4, cv::Scalar(1.0f, 1.0f, 1.0f, 0.0f));
	for (int y = 0; y < 64; ++y)
		for (int x = 0; x < 64; ++x)
			layers.at<cv::Vec4f>(y, x)[3] = 1.0f;
	LaplacianBlender blender;
	blender.configure(128, 64, 5);
	cv::Mat result(64, 128, CV_32FC3);
	blender.blend(layers, result);
	const auto at = [&](int x) { return result.at<cv::Vec3f>(32, x)[0]; };
	EXPECT_NEAR(at(8), 1.0f, 0.02f);
	EXPECT_NEAR(at(120), 0.0f, 0.02f);
	EXPECT_GT(at(60), at(68));
	EXPECT_GT(at(66), 0.05f) << "the blend reaches past the mask's edge";
	for (int x = 1; x < 128; ++x)
		EXPECT_LE(at(x), at(x - 1) + 1e-4f) << "monotone across the edge, x " << x;
}

struct Scene {
	std::unique_ptr<fit::FaceModel> model;
	FaceLayerBuilder builder;
	fit::Appearance appearance;
	transform::TransformResult transform;
	cv::Mat frame;
};

bool makeScene(Scene &s)
{
	if (!std::filesystem::exists(kFaceModel))
		return false;
	auto file = nn::ModelFile::readFile(kFaceModel);
	auto model = file ? fit::FaceModel::load(*file) : Result<fit::FaceModel>(file.status());
	if (!model)
		return false;
	s.model = std::make_unique<fit::FaceModel>(std::move(*model));
	EXPECT_TRUE(s.builder.configure(*s.model, { kW, kH, 5 }).isOk());
	s.appearance.textureSize = 8;
	s.appearance.albedo.assign(3 * 64, 0.0f);
	for (std::size_t i = 0; i < s.appearance.albedo.size(); ++i)
		s.appearance.albedo[i] = 0.5f + 0.02f * static_cast<float>(i % 7);
	s.appearance.lighting.row(0).setConstant(std::sqrt(4.0f * 3.14159265f));
	s.appearance.lighting.row(2).setConstant(-0.9f);
	s.appearance.lighting(1, 0) = 0.3f;
	s.appearance.valid = true;
	s.transform.valid = true;
	s.transform.delayFrames = 1;
	s.transform.rotation = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal();
	s.transform.translation = Eigen::Vector3f(1.0f, 2.0f, 55.0f);
	s.transform.focalPx = 650.0f;
	// A frame with detail everywhere: smooth colour gradients plus a fine pattern.
	s.frame.create(kH, kW, CV_8UC3);
	for (int y = 0; y < kH; ++y)
		for (int x = 0; x < kW; ++x)
			s.frame.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(60 + 100 * x / kW + 20 * std::sin(0.3 * y)),
								static_cast<uchar>(80 + 90 * y / kH + 20 * std::cos(0.23 * x)),
								static_cast<uchar>(120 + 40 * std::sin(0.05 * (x + y))));
	return true;
}

double maxAbsDiff(const cv::Mat &a, const cv::Mat &b) { return cv::norm(a, b, cv::NORM_INF); }

TEST(CpuCompositor, TheSameExpressionGivesTheFrameBack)
{
	Scene s;
	if (!makeScene(s))
		GTEST_SKIP() << "no face model at " << kFaceModel;
	const int smile = s.model->expressionIndex("mouthSmile_L");
	s.transform.source(smile) = 0.4f;
	s.transform.expression = s.transform.source;
	FaceLayers layers;
	ASSERT_TRUE(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, layers));
	auto compositor = makeCpuCompositor();
	ASSERT_TRUE(compositor->configure({ kW, kH, 5 }).isOk());
	cv::Mat out = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(out))) << compositor->lastError();
	EXPECT_LE(maxAbsDiff(out, s.frame), 2.0) << "v* = v: the face layer is the frame itself";
}

TEST(CpuCompositor, ANewExpressionChangesTheFaceAndNothingOutsideTheRegion)
{
	Scene s;
	if (!makeScene(s))
		GTEST_SKIP() << "no face model at " << kFaceModel;
	s.transform.expression(s.model->expressionIndex("mouthSmile_L")) = 1.0f;
	s.transform.expression(s.model->expressionIndex("mouthSmile_R")) = 1.0f;
	s.transform.expression(s.model->expressionIndex("jawOpen")) = 0.4f;
	FaceLayers layers;
	ASSERT_TRUE(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, layers));
	auto compositor = makeCpuCompositor();
	ASSERT_TRUE(compositor->configure({ kW, kH, 5 }).isOk());
	cv::Mat out = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(out))) << compositor->lastError();
	const PixelRect &r = layers.region;
	const cv::Rect roi(r.x, r.y, r.width, r.height);
	cv::Mat diff;
	cv::absdiff(out, s.frame, diff);
	cv::Mat outside = diff.clone();
	outside(roi).setTo(cv::Scalar::all(0));
	const double outsideMax = cv::norm(outside, cv::NORM_INF);
	EXPECT_EQ(outsideMax, 0.0) << "outside the region the frame is untouched";
	EXPECT_GT(cv::mean(diff(roi))[0] + cv::mean(diff(roi))[1], 0.5) << "the smile changed the face";
	// A fade of 0 sends the frame out as it came.
	layers.fade = 0.0f;
	cv::Mat faded = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(faded)));
	EXPECT_EQ(maxAbsDiff(faded, s.frame), 0.0);
	// Half a fade lands about half way.
	layers.fade = 0.5f;
	cv::Mat half = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(half)));
	cv::Mat halfDiff;
	cv::absdiff(half, s.frame, halfDiff);
	EXPECT_NEAR(cv::sum(halfDiff)[0] / std::max(1.0, cv::sum(diff)[0]), 0.5, 0.1);
}

TEST(CpuCompositor, RefusesAFrameOfTheWrongSizeAndARegionOutsideIt)
{
	Scene s;
	if (!makeScene(s))
		GTEST_SKIP() << "no face model at " << kFaceModel;
	FaceLayers layers;
	ASSERT_TRUE(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, layers));
	auto compositor = makeCpuCompositor();
	ASSERT_TRUE(compositor->configure({ kW, kH, 5 }).isOk());
	cv::Mat small(240, 320, CV_8UC3, cv::Scalar(1, 2, 3));
	EXPECT_FALSE(compositor->compose(layers, moodcam::test::bgrView(small)));
	EXPECT_NE(std::string(compositor->lastError()).find("size"), std::string::npos);
	layers.region.x = kW - 8;
	cv::Mat out = s.frame.clone();
	EXPECT_FALSE(compositor->compose(layers, moodcam::test::bgrView(out)));
	EXPECT_EQ(maxAbsDiff(out, s.frame), 0.0);
}

// The eye openings are warped like the mouth: with the lids opened wider (eyeWide), the whole new
// opening shows the source eye, stretched, not the source's lid skin where the lid has moved away.
// The source eye interiors are painted one flat colour so that "shows the eye" is measurable.
TEST(CpuCompositor, AWiderEyeShowsTheSourceEyeStretchedToTheNewLids)
{
	Scene s;
	if (!makeScene(s))
		GTEST_SKIP() << "no face model at " << kFaceModel;
	s.transform.translation = Eigen::Vector3f(0.0f, 1.0f, 32.0f); // close: the lids move by pixels
	const FaceHoles &holes = s.builder.holes();
	ASSERT_FALSE(holes.rightEye.empty());
	ASSERT_FALSE(holes.leftEye.empty());
	const cv::Vec3b eye(255, 0, 255);
	const auto polygon = [](const FaceLayers &l, std::span<const Eigen::Vector3f> positions, const std::vector<int> &loop) {
		std::vector<cv::Point> points;
		for (int v : loop) {
			const Eigen::Vector3f &p = positions[v];
			points.emplace_back(static_cast<int>(std::lround(l.camera.focalPx * p.x() / p.z() + l.camera.cx)),
					    static_cast<int>(std::lround(l.camera.focalPx * p.y() / p.z() + l.camera.cy)));
		}
		return points;
	};
	s.transform.expression(s.model->expressionIndex("eyeWide_L")) = 1.0f;
	s.transform.expression(s.model->expressionIndex("eyeWide_R")) = 1.0f;
	FaceLayers layers;
	ASSERT_TRUE(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, layers));
	for (const std::vector<int> *loop : { &holes.rightEye, &holes.leftEye })
		cv::fillPoly(s.frame, std::vector<std::vector<cv::Point>> { polygon(layers, layers.sourcePositions, *loop) }, eye);
	auto compositor = makeCpuCompositor();
	ASSERT_TRUE(compositor->configure({ kW, kH, 5 }).isOk());
	cv::Mat out = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(out))) << compositor->lastError();
	for (const std::vector<int> *loop : { &holes.rightEye, &holes.leftEye }) {
		cv::Mat wide(kH, kW, CV_8U, cv::Scalar(0)), narrow(kH, kW, CV_8U, cv::Scalar(0));
		cv::fillPoly(wide, std::vector<std::vector<cv::Point>> { polygon(layers, layers.targetPositions, *loop) }, 255);
		cv::fillPoly(narrow, std::vector<std::vector<cv::Point>> { polygon(layers, layers.sourcePositions, *loop) }, 255);
		cv::erode(wide, wide, cv::Mat::ones(5, 5, CV_8U)); // off the lid's edge, where the blend mixes
		cv::Mat opened = wide & ~narrow; // where the lid was and the eye now shows
		const int openedPixels = cv::countNonZero(opened), inside = cv::countNonZero(wide);
		ASSERT_GT(openedPixels, 20) << "eyeWide opens the lids by a few pixels at this distance";
		int eyeLike = 0, openedEyeLike = 0;
		for (int y = 0; y < kH; ++y)
			for (int x = 0; x < kW; ++x) {
				if (!wide.at<uchar>(y, x))
					continue;
				const bool isEye = cv::norm(cv::Vec3i(out.at<cv::Vec3b>(y, x)) - cv::Vec3i(eye), cv::NORM_INF) <= 24;
				eyeLike += isEye;
				openedEyeLike += isEye && opened.at<uchar>(y, x);
			}
		std::printf("eye opening: %d px inside, %d newly open; eye colour on %.1f %% of it, %.1f %% of the newly open\n", inside,
			    openedPixels, 100.0 * eyeLike / inside, 100.0 * openedEyeLike / openedPixels);
		EXPECT_GE(eyeLike, 0.95 * inside);
		EXPECT_GE(openedEyeLike, 0.95 * openedPixels);
	}
}

TEST(CpuCompositor, AnOpenedMouthShowsADarkCavityAndTeethNotStretchedLips)
{
	Scene s;
	if (!makeScene(s))
		GTEST_SKIP() << "no face model at " << kFaceModel;
	s.transform.translation = Eigen::Vector3f(0.0f, 1.0f, 32.0f); // close: the mouth is tens of pixels
	s.transform.expression(s.model->expressionIndex("jawOpen")) = 0.8f;
	FaceLayers layers;
	ASSERT_TRUE(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, layers));
	ASSERT_EQ(layers.mouth.amount, 1.0f);
	// The source's mouth area in a flat skin colour: without the interior the opening shows it.
	const cv::Vec3b skin(110, 140, 190);
	const auto project = [&](std::span<const Eigen::Vector3f> positions, int landmark) {
		const Eigen::Vector3f &p = positions[s.model->landmarkVertices[landmark]];
		return cv::Point(static_cast<int>(std::lround(layers.camera.focalPx * p.x() / p.z() + layers.camera.cx)),
				 static_cast<int>(std::lround(layers.camera.focalPx * p.y() / p.z() + layers.camera.cy)));
	};
	std::vector<cv::Point> outer, inner;
	for (int i = 48; i <= 59; ++i)
		outer.push_back(project(layers.sourcePositions, i));
	for (int i = 60; i <= 67; ++i)
		inner.push_back(project(layers.targetPositions, i));
	cv::Rect lips = cv::boundingRect(outer);
	lips -= cv::Point(10, 10), lips += cv::Size(20, 40);
	s.frame(lips).setTo(skin);
	auto compositor = makeCpuCompositor();
	ASSERT_TRUE(compositor->configure({ kW, kH, 5 }).isOk());
	cv::Mat out = s.frame.clone();
	ASSERT_TRUE(compositor->compose(layers, moodcam::test::bgrView(out))) << compositor->lastError();

	// Inside the target's inner lips, off their edge (where the blend mixes).
	cv::Mat opening(kH, kW, CV_8U, cv::Scalar(0));
	cv::fillPoly(opening, std::vector<std::vector<cv::Point>> { inner }, 255);
	cv::erode(opening, opening, cv::Mat::ones(5, 5, CV_8U));
	const int pixels = cv::countNonZero(opening);
	ASSERT_GT(pixels, 150) << "jawOpen 0.8 opens the mouth by many pixels at this distance";
	cv::Mat grey;
	cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
	double darkest = 255.0, brightest = 0.0;
	cv::minMaxLoc(grey, &darkest, &brightest, nullptr, nullptr, opening);
	const double skinGrey = 0.114 * skin[0] + 0.587 * skin[1] + 0.299 * skin[2];
	const cv::Rect box = cv::boundingRect(inner);
	const int middle = box.x + box.width / 2;
	// The middle column from the upper lip down: teeth (bright) first, then the cavity (dark).
	int firstInside = -1;
	for (int y = box.y; y < box.y + box.height && firstInside < 0; ++y)
		if (opening.at<uchar>(y, middle))
			firstInside = y;
	ASSERT_GE(firstInside, 0);
	const double cavity = cv::mean(grey, opening & (grey < 0.5 * skinGrey))[0];
	const int cavityPixels = cv::countNonZero(opening & (grey < 0.5 * skinGrey));
	std::printf("opened mouth: %d px inside; grey %.0f..%.0f (skin %.0f); %d px of cavity at %.0f; at the top of the middle %d\n",
		    pixels, darkest, brightest, skinGrey, cavityPixels, cavity, grey.at<uchar>(firstInside, middle));
	EXPECT_GE(cavityPixels, pixels / 3) << "a dark cavity, not the skin stretched";
	EXPECT_LT(darkest, 0.3 * skinGrey);
	EXPECT_GT(grey.at<uchar>(firstInside, middle), skinGrey) << "an upper tooth under the upper lip";
}

} // namespace
} // namespace moodcam::composite
