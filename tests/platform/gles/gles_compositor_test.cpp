// The GLES compositor against the CPU reference on synthetic frames (a shaded face over a textured
// background), and its contract: nothing outside the region changes, fade 0 and v* = v give the
// frame back, bad input is refused with the frame untouched, no heap per frame.
#include "platform/gles/gles_compositor.hpp"
#include "tests/support/cv_images.hpp"

#include "core/composite/face_layers.hpp"
#include "core/fit/appearance.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/fit/posed_face.hpp"
#include "core/nn/model_file.hpp"
#include "core/render/rasterizer.hpp"
#include "platform/egl/egl_context.hpp"
#include "platform/vision/cpu_compositor.hpp"
#include "tests/support/alloc_counter.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <string>

namespace moodcam::composite {
namespace {

const std::string kFaceModel = std::string(MOODCAM_MODEL_DIR) + "/face_model.mcm";
constexpr int kLevels = 5;
constexpr float kPi = std::numbers::pi_v<float>;

cv::Rect rectOf(const PixelRect &r) { return { r.x, r.y, r.width, r.height }; }

// PSNR (dB) of two 8-bit BGR images over the pixels where mask (CV_8U) is set, all of them
// without a mask: ∞ when equal.
double psnr(const cv::Mat &a, const cv::Mat &b, const cv::Mat &mask = cv::Mat())
{
	cv::Mat diff;
	cv::absdiff(a, b, diff);
	diff.convertTo(diff, CV_32F);
	diff = diff.mul(diff);
	const cv::Scalar sum = cv::sum(mask.empty() ? diff : diff.setTo(cv::Scalar::all(0), mask == 0));
	const double pixels = mask.empty() ? static_cast<double>(a.total()) : static_cast<double>(cv::countNonZero(mask));
	const double mse = (sum[0] + sum[1] + sum[2]) / (3.0 * std::max(pixels, 1.0));
	return mse == 0.0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 / mse);
}

// Where either image differs from the original.
cv::Mat changedPixels(const cv::Mat &original, const cv::Mat &a, const cv::Mat &b)
{
	cv::Mat da, db, mask;
	cv::absdiff(original, a, da);
	cv::absdiff(original, b, db);
	cv::transform(da + db, mask, cv::Matx13f(1.0f, 1.0f, 1.0f));
	return mask > 0;
}

// A made-up skin: smooth colour variation over the UV square, and lighting with the gauge
// L_00 = √4π and a little directional and second-order light.
fit::Appearance makeAppearance()
{
	fit::Appearance a;
	a.textureSize = 64;
	a.albedo.resize(3 * 64 * 64);
	for (int j = 0; j < 64; ++j)
		for (int i = 0; i < 64; ++i) {
			const float u = (i + 0.5f) / 64.0f, v = 1.0f - (j + 0.5f) / 64.0f;
			float *p = &a.albedo[3 * (static_cast<std::size_t>(j) * 64 + i)];
			p[0] = 0.70f + 0.10f * std::sin(6.0f * kPi * u) * std::cos(4.0f * kPi * v);
			p[1] = 0.50f + 0.08f * std::cos(5.0f * kPi * u + 0.4f);
			p[2] = 0.42f + 0.06f * std::sin(3.0f * kPi * (u + v));
		}
	for (int c = 0; c < 3; ++c) {
		a.lighting(0, c) = std::sqrt(4.0f * kPi);
		a.lighting(1, c) = 0.25f; // from above (y down)
		a.lighting(2, c) = -0.45f + 0.05f * c; // from the camera
		a.lighting(3, c) = -0.2f; // from the left
		a.lighting(4, c) = 0.04f;
		a.lighting(6, c) = 0.08f;
		a.lighting(8, c) = -0.05f;
	}
	a.valid = true;
	return a;
}

// A background with structure at every scale: smooth random colour fields plus fine stripes.
cv::Mat makeBackground(int width, int height, unsigned seed)
{
	std::mt19937 rng(seed);
	cv::Mat coarse(height / 40 + 2, width / 40 + 2, CV_32FC3);
	std::uniform_real_distribution<float> level(30.0f, 220.0f);
	for (int y = 0; y < coarse.rows; ++y)
		for (int x = 0; x < coarse.cols; ++x)
			coarse.at<cv::Vec3f>(y, x) = cv::Vec3f(level(rng), level(rng), level(rng));
	cv::Mat smooth;
	cv::resize(coarse, smooth, cv::Size(width, height), 0.0, 0.0, cv::INTER_CUBIC);
	cv::Mat frame(height, width, CV_8UC3);
	for (int y = 0; y < height; ++y)
		for (int x = 0; x < width; ++x) {
			const cv::Vec3f s = smooth.at<cv::Vec3f>(y, x);
			const float fine = 18.0f * std::sin(0.9f * x + 0.4f * y) + 10.0f * std::cos(0.31f * y - 0.2f * x);
			for (int c = 0; c < 3; ++c)
				frame.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(s[c] + fine * (c == 1 ? 0.6f : 1.0f));
		}
	return frame;
}

struct Pose {
	int width, height;
	float yawDeg, pitchDeg, rollDeg;
	Eigen::Vector3f translation; // cm
	float focalPx;
};

class GlesCompositorTest : public ::testing::Test
{
protected:
	static void SetUpTestSuite()
	{
		if (!std::filesystem::exists(kFaceModel))
			return;
		auto file = nn::ModelFile::readFile(kFaceModel);
		if (!file)
			return;
		auto model = fit::FaceModel::load(*file);
		if (model)
			model_ = new fit::FaceModel(std::move(*model));
	}
	static void TearDownTestSuite()
	{
		delete model_;
		model_ = nullptr;
	}

	void SetUp() override
	{
		auto context = EglContext::open(EglPlatform::Surfaceless);
		if (!context)
			GTEST_SKIP() << "no headless GLES 3: " << context.status().message();
		context_ = std::move(context).value();
		if (model_ == nullptr)
			GTEST_SKIP() << kFaceModel << " not built (the native build imports it)";
		appearance_ = makeAppearance();
	}

	int shape(const char *name) const
	{
		const int i = model_->expressionIndex(name);
		EXPECT_GE(i, 0) << name;
		return i;
	}

	// The frame of a scene: the background with the source face (v) rendered over it.
	cv::Mat renderFrame(const Pose &pose, const fit::ExpressionVector &source, unsigned seed)
	{
		cv::Mat frame = makeBackground(pose.width, pose.height, seed);
		fit::PosedFace face;
		EXPECT_TRUE(face.configure(*model_).isOk());
		fit::FitResult fit;
		fit.rotation = fit::rotationFromEuler(pose.yawDeg, pose.pitchDeg, pose.rollDeg);
		fit.translation = pose.translation;
		fit.focalPx = pose.focalPx;
		face.pose(identity_, source, fit);
		render::Rasterizer rasterizer;
		EXPECT_TRUE(rasterizer.configure(pose.width, pose.height).isOk());
		render::GBuffer gbuffer;
		gbuffer.resize(pose.width, pose.height);
		rasterizer.rasterize(face.view(), fit::PosedFace::camera(fit, pose.width, pose.height), gbuffer);
		fit::renderShaded(gbuffer, appearance_, moodcam::test::bgrView(frame));
		return frame;
	}

	transform::TransformResult transformFor(const Pose &pose, const fit::ExpressionVector &source, const fit::ExpressionVector &target)
	{
		transform::TransformResult t;
		t.valid = true;
		t.delayFrames = 1;
		t.source = source;
		t.expression = target;
		t.rotation = fit::rotationFromEuler(pose.yawDeg, pose.pitchDeg, pose.rollDeg);
		t.translation = pose.translation;
		t.focalPx = pose.focalPx;
		return t;
	}

	// A compositor on its own context (the fixture's first, then fresh ones).
	std::unique_ptr<GlesCompositor> makeGles(int width, int height)
	{
		if (!context_) {
			auto context = EglContext::open(EglPlatform::Surfaceless);
			EXPECT_TRUE(context) << context.status().message();
			if (context)
				context_ = std::move(context).value();
		}
		auto gles = std::make_unique<GlesCompositor>(std::move(context_));
		const Status s = gles->configure({ width, height, kLevels });
		EXPECT_TRUE(s.isOk()) << s.message();
		return gles;
	}

	static fit::FaceModel *model_;
	std::unique_ptr<EglContext> context_;
	fit::Appearance appearance_;
	fit::IdentityVector identity_ = fit::IdentityVector::Zero();
};

fit::FaceModel *GlesCompositorTest::model_ = nullptr;

TEST(EglContext, OpensAGles3ContextWithoutASurface)
{
	auto context = EglContext::open(EglPlatform::Surfaceless);
	if (!context)
		GTEST_SKIP() << "no headless GLES 3: " << context.status().message();
	EXPECT_EQ((*context)->platform(), EglPlatform::Surfaceless);
	EXPECT_EQ((*context)->version().rfind("OpenGL ES 3", 0), 0u) << (*context)->version();
	EXPECT_FALSE((*context)->renderer().empty());
	EXPECT_TRUE((*context)->isCurrent());
	EXPECT_TRUE((*context)->makeCurrent());
	// A second context on the same (shared) display; dropping it leaves the first one working.
	{
		auto other = EglContext::open(EglPlatform::Surfaceless);
		ASSERT_TRUE(other) << other.status().message();
		EXPECT_TRUE((*other)->isCurrent());
	}
	EXPECT_TRUE((*context)->makeCurrent());
	EXPECT_TRUE((*context)->hasGlExtension("GL_EXT_color_buffer_float") ||
		    (*context)->hasGlExtension("GL_EXT_color_buffer_half_float"));
	EXPECT_FALSE((*context)->hasGlExtension("GL_EXT_color_buffer"));
}

TEST(EglContext, AMissingRenderNodeIsNamed)
{
	auto context = EglContext::open(EglPlatform::Gbm, "/nonexistent/renderD199");
	ASSERT_FALSE(context);
	EXPECT_NE(context.status().message().find("/nonexistent/renderD199"), std::string::npos) << context.status().message();
}

TEST_F(GlesCompositorTest, AgreesWithTheCpuReference)
{
	struct Case {
		const char *name;
		Pose pose;
		std::vector<std::pair<const char *, float>> source, target;
		bool interior = false; // the target opens the mouth past the source: the drawn interior shows
	};
	const std::vector<Case> cases = {
		{ "640x480 frontal, smile, open jaw, wide eyes",
		  { 640, 480, 0.0f, 0.0f, 0.0f, { 0.5f, 1.0f, 50.0f }, 1000.0f },
		  { { "jawOpen", 0.15f } },
		  { { "mouthSmile_L", 0.8f },
		    { "mouthSmile_R", 0.8f },
		    { "jawOpen", 0.45f },
		    { "eyeWide_L", 0.8f },
		    { "eyeWide_R", 0.8f } } },
		{ "640x480 turned, jaw closing",
		  { 640, 480, 22.0f, -8.0f, 5.0f, { -2.0f, 0.0f, 52.0f }, 1000.0f },
		  { { "jawOpen", 0.5f }, { "mouthFunnel", 0.3f } },
		  { { "mouthSmile_L", 0.6f }, { "jawOpen", 0.1f } } },
		{ "1280x720 frontal, smile",
		  { 1280, 720, -5.0f, 4.0f, 0.0f, { 3.0f, -2.0f, 48.0f }, 1000.0f },
		  {},
		  { { "mouthSmile_L", 0.8f }, { "mouthSmile_R", 0.8f }, { "jawOpen", 0.25f } } },
		{ "1280x720 at the frame's edge, frown, squint",
		  { 1280, 720, -30.0f, 10.0f, -8.0f, { 25.0f, 9.5f, 55.0f }, 1100.0f },
		  { { "mouthSmile_R", 0.5f } },
		  { { "mouthFrown_L", 0.7f },
		    { "mouthFrown_R", 0.7f },
		    { "jawOpen", 0.35f },
		    { "eyeSquint_L", 0.6f },
		    { "eyeSquint_R", 0.6f } } },
		{ "640x480 close, turned, a closed mouth dropped open",
		  { 640, 480, 12.0f, 5.0f, -6.0f, { 0.0f, 1.0f, 34.0f }, 700.0f },
		  {},
		  { { "jawOpen", 0.8f }, { "browInnerUp_L", 0.8f }, { "browInnerUp_R", 0.8f } },
		  true },
	};
	for (const Case &c : cases) {
		SCOPED_TRACE(c.name);
		fit::ExpressionVector source = fit::ExpressionVector::Zero(), target = fit::ExpressionVector::Zero();
		for (const auto &[name, value] : c.source)
			source(shape(name)) = value;
		for (const auto &[name, value] : c.target)
			target(shape(name)) = value;
		const cv::Mat frame = renderFrame(c.pose, source, 7);
		FaceLayerBuilder builder;
		ASSERT_TRUE(builder.configure(*model_, { c.pose.width, c.pose.height, kLevels }).isOk());
		FaceLayers layers;
		ASSERT_TRUE(builder.build(identity_, transformFor(c.pose, source, target), appearance_, 1, 1.0f, layers));
		if (c.interior) {
			EXPECT_EQ(layers.mouth.amount, 1.0f);
		}

		auto cpu = makeCpuCompositor();
		ASSERT_TRUE(cpu->configure({ c.pose.width, c.pose.height, kLevels }).isOk());
		cv::Mat expected = frame.clone();
		ASSERT_TRUE(cpu->compose(layers, moodcam::test::bgrView(expected))) << cpu->lastError();

		auto gles = makeGles(c.pose.width, c.pose.height);
		cv::Mat out = frame.clone();
		ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(out))) << gles->lastError();

		const cv::Rect roi = rectOf(layers.region);
		// Over the whole region (what goes out) and over the pixels the composition changed
		// (where the two could differ: unchanged background would only pad the score).
		const cv::Mat changed = changedPixels(frame(roi), out(roi), expected(roi));
		const double changedShare = static_cast<double>(cv::countNonZero(changed)) / static_cast<double>(roi.area());
		EXPECT_GT(changedShare, 0.05) << "the new expression changes the face";
		const double regionDb = psnr(out(roi), expected(roi)), changedDb = psnr(out(roi), expected(roi), changed);
		std::printf("[ PSNR     ] %s: region %dx%d at (%d, %d), %.0f%% changed: GLES vs CPU %.2f dB over the region, %.2f dB over "
			    "the changed pixels, largest difference %.0f\n",
			    c.name, roi.width, roi.height, roi.x, roi.y, 100.0 * changedShare, regionDb, changedDb,
			    cv::norm(out(roi), expected(roi), cv::NORM_INF));
		EXPECT_GE(regionDb, 35.0);
		EXPECT_GE(changedDb, 35.0);

		// Outside the region: the frame exactly as it came.
		cv::Mat outside;
		cv::absdiff(out, frame, outside);
		outside(roi).setTo(cv::Scalar::all(0));
		EXPECT_EQ(cv::norm(outside, cv::NORM_INF), 0.0);
	}
}

TEST_F(GlesCompositorTest, AFadeOfZeroGivesTheFrameBack)
{
	const Pose pose { 640, 480, 10.0f, 0.0f, 0.0f, { 0.0f, 0.0f, 50.0f }, 1000.0f };
	fit::ExpressionVector source = fit::ExpressionVector::Zero(), target = source;
	target(shape("jawOpen")) = 0.5f;
	const cv::Mat frame = renderFrame(pose, source, 3);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model_, { pose.width, pose.height, kLevels }).isOk());
	FaceLayers layers;
	ASSERT_TRUE(builder.build(identity_, transformFor(pose, source, target), appearance_, 1, 0.0f, layers));
	auto gles = makeGles(pose.width, pose.height);
	cv::Mat out = frame.clone();
	ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(out))) << gles->lastError();
	EXPECT_LE(cv::norm(out, frame, cv::NORM_INF), 1.0);
}

TEST_F(GlesCompositorTest, TheSameExpressionGivesTheFrameBack)
{
	for (const Pose &pose : { Pose { 640, 480, 0.0f, 0.0f, 0.0f, { 0.0f, 0.0f, 50.0f }, 1000.0f },
				  Pose { 1280, 720, 25.0f, -10.0f, 6.0f, { -4.0f, 2.0f, 45.0f }, 1000.0f } }) {
		fit::ExpressionVector v = fit::ExpressionVector::Zero();
		v(shape("mouthSmile_L")) = 0.4f;
		v(shape("jawOpen")) = 0.3f;
		const cv::Mat frame = renderFrame(pose, v, 11);
		FaceLayerBuilder builder;
		ASSERT_TRUE(builder.configure(*model_, { pose.width, pose.height, kLevels }).isOk());
		FaceLayers layers;
		ASSERT_TRUE(builder.build(identity_, transformFor(pose, v, v), appearance_, 1, 1.0f, layers));
		auto gles = makeGles(pose.width, pose.height);
		cv::Mat out = frame.clone();
		ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(out))) << gles->lastError();
		const cv::Rect roi = rectOf(layers.region);
		const double db = psnr(out(roi), frame(roi));
		std::printf("[ PSNR     ] v* = v at %dx%d: output vs input %.2f dB\n", pose.width, pose.height, db);
		EXPECT_GE(db, 40.0) << "the face layer reproduces the frame";
	}
}

TEST_F(GlesCompositorTest, RefusesBadInputAndLeavesTheFrameAlone)
{
	const Pose pose { 640, 480, 0.0f, 0.0f, 0.0f, { 0.0f, 0.0f, 50.0f }, 1000.0f };
	fit::ExpressionVector source = fit::ExpressionVector::Zero(), target = source;
	target(shape("jawOpen")) = 0.5f;
	const cv::Mat frame = renderFrame(pose, source, 5);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model_, { pose.width, pose.height, kLevels }).isOk());
	FaceLayers layers;
	ASSERT_TRUE(builder.build(identity_, transformFor(pose, source, target), appearance_, 1, 1.0f, layers));
	auto gles = makeGles(pose.width, pose.height);

	cv::Mat small(240, 320, CV_8UC3, cv::Scalar(1, 2, 3));
	EXPECT_FALSE(gles->compose(layers, moodcam::test::bgrView(small)));
	EXPECT_NE(std::string(gles->lastError()).find("size"), std::string::npos) << gles->lastError();

	cv::Mat out = frame.clone();
	FaceLayers shifted = layers;
	shifted.region.x = pose.width - 8;
	EXPECT_FALSE(gles->compose(shifted, moodcam::test::bgrView(out)));
	EXPECT_NE(std::string(gles->lastError()).find("region"), std::string::npos) << gles->lastError();
	FaceLayers unaligned = layers;
	unaligned.region.width -= 1;
	EXPECT_FALSE(gles->compose(unaligned, moodcam::test::bgrView(out)));
	FaceLayers noAppearance = layers;
	noAppearance.appearance = nullptr;
	EXPECT_FALSE(gles->compose(noAppearance, moodcam::test::bgrView(out)));
	EXPECT_NE(std::string(gles->lastError()).find("appearance"), std::string::npos) << gles->lastError();
	EXPECT_EQ(cv::norm(out, frame, cv::NORM_INF), 0.0);

	// And it still composes afterwards.
	EXPECT_TRUE(gles->compose(layers, moodcam::test::bgrView(out))) << gles->lastError();
	EXPECT_STREQ(gles->lastError(), "");
}

TEST_F(GlesCompositorTest, AFrameWithPaddedRowsComposesAsAPackedOne)
{
	const Pose pose { 640, 480, -12.0f, 0.0f, 0.0f, { 1.0f, 0.0f, 50.0f }, 1000.0f };
	fit::ExpressionVector source = fit::ExpressionVector::Zero(), target = source;
	target(shape("mouthSmile_L")) = 0.9f;
	const cv::Mat frame = renderFrame(pose, source, 9);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model_, { pose.width, pose.height, kLevels }).isOk());
	FaceLayers layers;
	ASSERT_TRUE(builder.build(identity_, transformFor(pose, source, target), appearance_, 1, 1.0f, layers));
	auto gles = makeGles(pose.width, pose.height);
	cv::Mat packed = frame.clone();
	ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(packed))) << gles->lastError();
	// Rows 1925 bytes apart: not a whole number of pixels, so GL cannot step them itself.
	for (int padding : { 64, 1 }) {
		cv::Mat storage(pose.height, pose.width * 3 + padding, CV_8UC1, cv::Scalar(0));
		cv::Mat padded(pose.height, pose.width, CV_8UC3, storage.data, storage.step[0]);
		frame.copyTo(padded);
		ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(padded))) << gles->lastError();
		EXPECT_EQ(cv::norm(padded, packed, cv::NORM_INF), 0.0) << "padding " << padding;
	}
}

TEST_F(GlesCompositorTest, ComposesWithoutHeapAfterWarmUp)
{
	const Pose pose { 640, 480, 0.0f, 0.0f, 0.0f, { 0.0f, 0.0f, 50.0f }, 1000.0f };
	fit::ExpressionVector source = fit::ExpressionVector::Zero(), target = source;
	target(shape("mouthSmile_R")) = 0.7f;
	const cv::Mat frame = renderFrame(pose, source, 1);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model_, { pose.width, pose.height, kLevels }).isOk());
	FaceLayers layers;
	ASSERT_TRUE(builder.build(identity_, transformFor(pose, source, target), appearance_, 1, 1.0f, layers));
	auto gles = makeGles(pose.width, pose.height);
	cv::Mat out = frame.clone();
	for (int i = 0; i < 3; ++i)
		ASSERT_TRUE(gles->compose(layers, moodcam::test::bgrView(out))) << gles->lastError();
	const long before = test::allocationCount();
	bool ok = true;
	for (int i = 0; i < 20; ++i) {
		// The region moves and resizes as a real face would.
		FaceLayers moved = layers;
		moved.region.x = std::max(0, layers.region.x - 16 * (i % 3));
		moved.region.width = std::min(pose.width - moved.region.x, layers.region.width + 16 * (i % 2));
		moved.fade = 0.5f + 0.025f * static_cast<float>(i);
		frame.copyTo(out);
		ok = gles->compose(moved, moodcam::test::bgrView(out)) && ok;
	}
	const long allocations = test::allocationCount() - before;
	EXPECT_TRUE(ok) << gles->lastError();
	EXPECT_EQ(allocations, 0);
}

} // namespace
} // namespace moodcam::composite
