// Appearance by synthesis: a textured ellipsoid "head" under known SH lighting is rendered with
// renderShaded(), the estimator recovers albedo and lighting from those frames, and rendering them
// back must reproduce the frames; several head poses pin down the lighting itself. Bad frames and
// settings are refused with messages that name the problem.
#include "core/fit/appearance.hpp"

#include "core/base/owned_image.hpp"
#include "core/render/rasterizer.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/test_meshes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

namespace moodcam::fit {
namespace {

using render::Camera;
using render::GBuffer;
using render::MeshView;
using render::ShLighting;
using render::Triangle;

constexpr float kPi = std::numbers::pi_v<float>;
constexpr int kWidth = 640;
constexpr int kHeight = 480;

using test::TestMesh;

// The head turned by yawRad about the vertical axis, then pitchRad about the horizontal one, and
// moved to `at`; normals recomputed.
TestMesh posed(const TestMesh &model, float yawRad, float pitchRad, const Eigen::Vector3f &at)
{
	TestMesh m = model;
	const Eigen::Matrix3f r =
		(Eigen::AngleAxisf(pitchRad, Eigen::Vector3f::UnitX()) * Eigen::AngleAxisf(yawRad, Eigen::Vector3f::UnitY()))
			.toRotationMatrix();
	for (Eigen::Vector3f &p : m.positions)
		p = r * p + at;
	m.normals.resize(m.positions.size());
	render::computeVertexNormals(m.positions, m.triangles, m.normals);
	return m;
}

// A smooth albedo of a few cycles over the texture, within 0.25..0.8.
Appearance trueAppearance(int size)
{
	Appearance a;
	a.textureSize = size;
	a.albedo.resize(3 * static_cast<std::size_t>(size) * size);
	for (int j = 0; j < size; ++j)
		for (int i = 0; i < size; ++i) {
			const float u = (i + 0.5f) / size, v = 1.0f - (j + 0.5f) / size;
			float *p = &a.albedo[3 * (static_cast<std::size_t>(j) * size + i)];
			p[0] = 0.60f + 0.20f * std::sin(4.0f * kPi * u) * std::cos(3.0f * kPi * v);
			p[1] = 0.45f + 0.15f * std::cos(6.0f * kPi * u + 0.5f) * std::sin(2.0f * kPi * v + 0.3f);
			p[2] = 0.35f + 0.10f * std::sin(2.0f * kPi * u + 4.0f * kPi * v);
		}
	// Ambient plus a lobe from the upper left, in front: L(ω) = a + b·(ω·ω_L) projects to
	// L_00 = a√4π and L_1m = b·(4π/3)·c1·ω_L (components in Y's order y, z, x); some l = 2 on top.
	const Eigen::Vector3f toLight = Eigen::Vector3f(-0.4f, -0.5f, -0.75f).normalized();
	const Eigen::Vector3f colour(1.0f, 0.92f, 0.8f);
	for (int c = 0; c < 3; ++c) {
		const float ambient = 0.55f * colour[c], lobe = 0.35f * colour[c];
		const float k = lobe * 4.0f * kPi / 3.0f * render::kShY1;
		a.lighting.col(c) << ambient * std::sqrt(4.0f * kPi), k * toLight.y(), k * toLight.z(), k * toLight.x(), 0.08f, -0.05f,
			0.1f * colour[c], 0.04f, -0.06f;
	}
	a.valid = true;
	return a;
}

// PSNR (dB) over the pixels the G-buffer covers, all three channels.
double maskedPsnr(const ImageView &a, const ImageView &b, const GBuffer &g)
{
	double sum = 0.0;
	long n = 0;
	for (int y = 0; y < g.height; ++y)
		for (int x = 0; x < g.width; ++x) {
			if (!g.covered(x, y))
				continue;
			for (int c = 0; c < 3; ++c) {
				const double d = double(a.row(0, y)[3 * x + c]) - double(b.row(0, y)[3 * x + c]);
				sum += d * d;
			}
			n += 3;
		}
	return 10.0 * std::log10(255.0 * 255.0 / std::max(sum / std::max(n, 1L), 1e-12));
}

class AppearanceTest : public ::testing::Test
{
protected:
	void SetUp() override
	{
		camera_.focalPx = 600.0f;
		camera_.cx = 320.0f;
		camera_.cy = 240.0f;
		camera_.width = kWidth;
		camera_.height = kHeight;
		ASSERT_TRUE(rasterizer_.configure(kWidth, kHeight).isOk());
	}

	// One frame of the head in a pose: background, then the true appearance rendered over it.
	struct Frame {
		OwnedImage image { PixelFormat::Bgr888, kWidth, kHeight };
		GBuffer gbuffer;
	};
	void shoot(Frame &f, float yawRad = 0.0f, float pitchRad = 0.0f) const
	{
		f.gbuffer.resize(kWidth, kHeight);
		const TestMesh m = posed(head_, yawRad, pitchRad, { 1.0f, -0.5f, 50.0f });
		rasterizer_.rasterize(m.view(), camera_, f.gbuffer);
		std::uint8_t *p = f.image.data();
		for (int i = 0; i < kWidth * kHeight; ++i) {
			p[3 * i] = 90;
			p[3 * i + 1] = 120;
			p[3 * i + 2] = 60;
		}
		renderShaded(f.gbuffer, truth_, f.image.view());
	}

	// Renders an estimate into a black frame and compares it with f inside the mask.
	double psnrAgainst(const Appearance &estimate, const Frame &f) const
	{
		OwnedImage back(PixelFormat::Bgr888, kWidth, kHeight);
		renderShaded(f.gbuffer, estimate, back.view());
		return maskedPsnr(back.view(), f.image.view(), f.gbuffer);
	}

	Camera camera_;
	render::Rasterizer rasterizer_;
	// About 195 × 245 pixels at 50 cm: the size of a face in a 640 × 480 call.
	const TestMesh head_ = test::makeEllipsoid(Eigen::Vector3f::Zero(), { 8.0f, 10.0f, 9.0f }, 64, 32);
	const Appearance truth_ = trueAppearance(256);
};

TEST_F(AppearanceTest, SyntheticFrameIsAFaceSizedUnclippedImage)
{
	Frame f;
	shoot(f);
	int x0 = kWidth, x1 = 0, y0 = kHeight, y1 = 0, saturated = 0;
	for (int y = 0; y < kHeight; ++y)
		for (int x = 0; x < kWidth; ++x) {
			if (!f.gbuffer.covered(x, y))
				continue;
			x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
			const std::uint8_t *bgr = f.image.view().row(0, y) + 3 * x;
			saturated += *std::max_element(bgr, bgr + 3) == 255 || *std::min_element(bgr, bgr + 3) == 0;
			const Eigen::Vector3f s = render::shade(truth_.lighting, f.gbuffer.normal[f.gbuffer.index(x, y)]);
			ASSERT_GT(s.minCoeff(), 0.1f) << "the test light leaves part of the head black";
		}
	EXPECT_NEAR(x1 - x0, 195, 10);
	EXPECT_NEAR(y1 - y0, 245, 10);
	EXPECT_EQ(saturated, 0);
}

TEST_F(AppearanceTest, OneFrameIsReproducedAbove35Db)
{
	Frame f;
	shoot(f);
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure({}).isOk());
	const Status added = estimator.addFrame(f.image.view(), f.gbuffer);
	ASSERT_TRUE(added.isOk()) << added.message();
	EXPECT_GT(estimator.observations(), 30000u);
	Result<Appearance> estimate = estimator.solve();
	ASSERT_TRUE(estimate.isOk()) << estimate.status().message();
	ASSERT_TRUE(estimate->valid);
	const double psnr = psnrAgainst(*estimate, f);
	EXPECT_GE(psnr, 35.0);
	RecordProperty("psnr_db", std::to_string(psnr));

	// Gauge: the constant term of every channel's shading is 1.
	for (int c = 0; c < 3; ++c)
		EXPECT_NEAR(estimate->lighting(0, c), std::sqrt(4.0f * kPi), 1e-4f);
}

// Texels no pixel reaches (the back of the head) are filled from their neighbours: finite, and
// within the range of the observed albedo, as push-pull only averages.
TEST_F(AppearanceTest, UnobservedTexelsAreFilledWithoutHoles)
{
	Frame f;
	shoot(f);
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure({}).isOk());
	ASSERT_TRUE(estimator.addFrame(f.image.view(), f.gbuffer).isOk());
	Result<Appearance> estimate = estimator.solve();
	ASSERT_TRUE(estimate.isOk());
	const int size = estimate->textureSize;
	ASSERT_EQ(estimate->albedo.size(), 3u * size * size);
	// Observed: the front, u in 0.3..0.7, v in 0.2..0.8; its albedo range bounds every texel.
	Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = Eigen::Vector3f::Constant(-1e9f);
	for (int j = size / 5; j < 4 * size / 5; ++j)
		for (int i = 3 * size / 10; i < 7 * size / 10; ++i) {
			lo = lo.cwiseMin(estimate->texel(i, j));
			hi = hi.cwiseMax(estimate->texel(i, j));
		}
	for (int j = 0; j < size; ++j)
		for (int i = 0; i < size; ++i) {
			const Eigen::Vector3f t = estimate->texel(i, j);
			ASSERT_TRUE(t.allFinite()) << "texel " << i << "," << j;
			ASSERT_TRUE((t.array() >= lo.array() - 0.05f).all() && (t.array() <= hi.array() + 0.05f).all())
				<< "texel " << i << "," << j << " = " << t.transpose() << " outside " << lo.transpose() << " .. "
				<< hi.transpose();
		}
	// The back (u near 0) was never seen, yet is not black.
	EXPECT_GT(estimate->texel(2, size / 2).minCoeff(), 0.1f);
	// The fill continues the observed albedo without a step. The smooth truth changes by at most
	// 0.01 per texel; texels seen by one or two pixels at a grazing angle fit those pixels exactly
	// but are noisier (up to ~0.06); a missing fill leaves steps of ~0.3 at the observed edge.
	float worstStep = 0.0f;
	for (int j = 0; j + 1 < size; ++j)
		for (int i = 0; i + 1 < size; ++i) {
			const Eigen::Vector3f t = estimate->texel(i, j);
			worstStep = std::max({ worstStep, (estimate->texel(i + 1, j) - t).cwiseAbs().maxCoeff(),
					       (estimate->texel(i, j + 1) - t).cwiseAbs().maxCoeff() });
		}
	EXPECT_LT(worstStep, 0.1f);
}

// One view cannot tell albedo from shading (each texel is seen under one normal only), nor can a
// head that only turns left and right (a texel keeps its n_y, so shading by n_y looks like albedo);
// turning and nodding can. The recovered lighting then matches the truth in the gauge (constant
// shading 1) over the normals a face shows the camera, and so does the albedo.
TEST_F(AppearanceTest, FivePosesRecoverTheLighting)
{
	AppearanceSettings settings;
	settings.maxFrames = 5;
	settings.iterations = 30;
	settings.lightingRegularisation = 0.0f;
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure(settings).isOk());
	Frame frames[5];
	const float yaws[5] = { 0.0f, -0.5f, 0.5f, 0.0f, 0.0f };
	const float pitches[5] = { 0.0f, 0.0f, 0.0f, -0.35f, 0.35f };
	for (int k = 0; k < 5; ++k) {
		shoot(frames[k], yaws[k], pitches[k]);
		ASSERT_TRUE(estimator.addFrame(frames[k].image.view(), frames[k].gbuffer).isOk());
	}
	EXPECT_EQ(estimator.frames(), 5);
	Result<Appearance> estimate = estimator.solve();
	ASSERT_TRUE(estimate.isOk()) << estimate.status().message();
	for (int k = 0; k < 5; ++k)
		EXPECT_GE(psnrAgainst(*estimate, frames[k]), 35.0) << "pose " << k;

	ShLighting truthInGauge = truth_.lighting;
	Eigen::Vector3f gauge;
	for (int c = 0; c < 3; ++c) {
		gauge[c] = truth_.lighting(0, c) / std::sqrt(4.0f * kPi);
		truthInGauge.col(c) /= gauge[c];
	}
	float worst = 0.0f;
	for (int i = 0; i < 2000; ++i) {
		// Normals spread over the cone of 60° around the view direction.
		const float t = std::acos(1.0f - (1.0f - 0.5f) * (i + 0.5f) / 2000.0f), p = 2.4f * i;
		const Eigen::Vector3f n(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), -std::cos(t));
		const Eigen::Vector3f want = render::shade(truthInGauge, n), got = render::shade(estimate->lighting, n);
		worst = std::max(worst, (got - want).cwiseQuotient(want).cwiseAbs().maxCoeff());
	}
	RecordProperty("worst_shading_error", std::to_string(worst));
	EXPECT_LT(worst, 0.02f);

	// The albedo of the texel facing the camera in the first pose, in the same gauge.
	const Eigen::Vector2f front(0.5f, 0.5f);
	const Eigen::Vector3f want = truth_.albedoAt(front).cwiseProduct(gauge);
	EXPECT_LT((estimate->albedoAt(front) - want).cwiseQuotient(want).cwiseAbs().maxCoeff(), 0.02f)
		<< estimate->albedoAt(front).transpose() << " vs " << want.transpose();
}

TEST_F(AppearanceTest, RenderShadedTouchesOnlyCoveredPixelsAndAllocatesNothing)
{
	Frame f;
	shoot(f);
	OwnedImage out(PixelFormat::Bgr888, kWidth, kHeight);
	std::memset(out.data(), 7, out.bytes().size());
	const long before = test::allocationCount();
	renderShaded(f.gbuffer, truth_, out.view());
	EXPECT_EQ(test::allocationCount() - before, 0);
	for (int y = 0; y < kHeight; ++y)
		for (int x = 0; x < kWidth; ++x) {
			const std::uint8_t *p = out.view().row(0, y) + 3 * x;
			if (!f.gbuffer.covered(x, y))
				ASSERT_TRUE(p[0] == 7 && p[1] == 7 && p[2] == 7) << "background pixel " << x << "," << y << " written";
			else
				ASSERT_TRUE(std::memcmp(p, f.image.view().row(0, y) + 3 * x, 3) == 0);
		}
}

TEST(Appearance, AlbedoAtIsBilinearWithRowZeroAtTheTop)
{
	Appearance a;
	a.textureSize = 4;
	a.albedo.assign(3 * 16, 0.0f);
	for (int j = 0; j < 4; ++j)
		for (int i = 0; i < 4; ++i)
			a.albedo[3 * (j * 4 + i)] = static_cast<float>(10 * j + i);
	// Texel (i, j) is centred on u = (i + ½)/4, v = 1 − (j + ½)/4.
	EXPECT_FLOAT_EQ(a.albedoAt({ 0.125f, 0.875f })[0], 0.0f);
	EXPECT_FLOAT_EQ(a.albedoAt({ 0.375f, 0.875f })[0], 1.0f);
	EXPECT_FLOAT_EQ(a.albedoAt({ 0.125f, 0.625f })[0], 10.0f);
	EXPECT_FLOAT_EQ(a.albedoAt({ 0.25f, 0.75f })[0], 5.5f);
	// Clamped to the edge texels outside the centres.
	EXPECT_FLOAT_EQ(a.albedoAt({ 1.0f, 0.0f })[0], 33.0f);
	EXPECT_FLOAT_EQ(a.albedoAt({ -0.5f, 2.0f })[0], 0.0f);
}

TEST_F(AppearanceTest, RefusesFramesThatDoNotFit)
{
	Frame f;
	shoot(f);
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure({}).isOk());

	OwnedImage small(PixelFormat::Bgr888, 320, 240);
	const Status wrongSize = estimator.addFrame(small.view(), f.gbuffer);
	ASSERT_FALSE(wrongSize.isOk());
	EXPECT_NE(wrongSize.message().find("320x240"), std::string::npos) << wrongSize.message();
	EXPECT_NE(wrongSize.message().find("640x480"), std::string::npos) << wrongSize.message();

	OwnedImage rgb(PixelFormat::Rgb888, kWidth, kHeight);
	const Status wrongFormat = estimator.addFrame(rgb.view(), f.gbuffer);
	ASSERT_FALSE(wrongFormat.isOk());
	EXPECT_NE(wrongFormat.message().find("rgb888"), std::string::npos) << wrongFormat.message();

	GBuffer empty;
	empty.resize(kWidth, kHeight);
	const Status nothing = estimator.addFrame(f.image.view(), empty);
	ASSERT_FALSE(nothing.isOk());
	EXPECT_NE(nothing.message().find("covers no"), std::string::npos) << nothing.message();

	EXPECT_EQ(estimator.frames(), 0);
	const Result<Appearance> none = estimator.solve();
	ASSERT_FALSE(none.isOk());
	EXPECT_NE(none.status().message().find("no observations"), std::string::npos) << none.status().message();
}

TEST_F(AppearanceTest, RefusesFramesBeyondTheMaximum)
{
	Frame f;
	shoot(f);
	AppearanceSettings settings;
	settings.maxFrames = 2;
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure(settings).isOk());
	ASSERT_TRUE(estimator.addFrame(f.image.view(), f.gbuffer).isOk());
	ASSERT_TRUE(estimator.addFrame(f.image.view(), f.gbuffer).isOk());
	const Status third = estimator.addFrame(f.image.view(), f.gbuffer);
	ASSERT_FALSE(third.isOk());
	EXPECT_NE(third.message().find("2 frames"), std::string::npos) << third.message();
	estimator.reset();
	EXPECT_EQ(estimator.frames(), 0);
	EXPECT_TRUE(estimator.addFrame(f.image.view(), f.gbuffer).isOk());
}

TEST(Appearance, RefusesBadSettings)
{
	AppearanceEstimator estimator;
	AppearanceSettings s;
	s.textureSize = 2;
	Status st = estimator.configure(s);
	ASSERT_FALSE(st.isOk());
	EXPECT_NE(st.message().find("texture size 2"), std::string::npos) << st.message();
	s = {};
	s.iterations = 0;
	EXPECT_FALSE(estimator.configure(s).isOk());
	s = {};
	s.lightingRegularisation = -1.0f;
	EXPECT_FALSE(estimator.configure(s).isOk());
	s = {};
	s.maxFrames = 0;
	EXPECT_FALSE(estimator.configure(s).isOk());
	const Status unconfigured = estimator.addFrame({}, {});
	ASSERT_FALSE(unconfigured.isOk());
	EXPECT_NE(unconfigured.message().find("configure()"), std::string::npos) << unconfigured.message();
}

} // namespace
} // namespace moodcam::fit
