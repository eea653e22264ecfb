// The face's appearance by synthesis (a rendered face with known albedo and lighting), and the fit
// stage end to end on rendered frames: calibration, appearance, no allocations after, forgetting.
#include "core/fit/fit_stage.hpp"

#include "core/base/owned_image.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tools/synth/synthetic_face.hpp"

#include "tests/support/shipped_face_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

namespace moodcam::fit {
namespace {

const std::string &kFaceModel = test::kShippedFaceModel;
constexpr int kW = 640, kH = 480;

std::unique_ptr<FaceModel> loadModel() { return test::loadShippedFaceModel(); }

// Skin with a gentle pattern in UV space, and a key light from the upper left over a soft fill.
Appearance knownAppearance()
{
	Appearance a;
	a.textureSize = 256;
	a.albedo.resize(3 * 256 * 256);
	constexpr float kPi = std::numbers::pi_v<float>;
	for (int j = 0; j < 256; ++j)
		for (int i = 0; i < 256; ++i) {
			const float u = (i + 0.5f) / 256.0f, v = 1.0f - (j + 0.5f) / 256.0f;
			const float m = 1.0f + 0.15f * std::sin(8.0f * kPi * u) * std::sin(6.0f * kPi * v);
			float *p = &a.albedo[3 * (j * 256 + i)];
			p[0] = 0.78f * m, p[1] = 0.58f * m, p[2] = 0.47f * m;
		}
	a.lighting.setZero();
	for (int c = 0; c < 3; ++c) {
		a.lighting(0, c) = 2.6f; // ambient
		a.lighting(1, c) = 0.9f; // from above (y down: light towards +y shines on upward normals… sign per basis)
		a.lighting(3, c) = -0.7f; // from the left
		a.lighting(2, c) = -1.2f; // from the camera side
		a.lighting(6, c) = 0.2f;
	}
	a.valid = true;
	return a;
}

double psnrInside(const ImageView &a, const ImageView &b, const render::GBuffer &g)
{
	double se = 0.0;
	long n = 0;
	for (int y = 0; y < a.height; ++y)
		for (int x = 0; x < a.width; ++x) {
			if (!g.covered(x, y))
				continue;
			for (int c = 0; c < 3; ++c) {
				const double d = double(a.row(0, y)[3 * x + c]) - double(b.row(0, y)[3 * x + c]);
				se += d * d;
			}
			n += 3;
		}
	return n ? 10.0 * std::log10(255.0 * 255.0 / (se / n)) : 0.0;
}

// Renders the synthetic person's face (exact geometry, known appearance) over a grey frame.
struct FaceRenderer {
	const FaceModel &model;
	PosedFace posed;
	render::Rasterizer rasterizer;
	render::GBuffer gbuffer;
	explicit FaceRenderer(const FaceModel &m) : model(m)
	{
		EXPECT_TRUE(posed.configure(m));
		EXPECT_TRUE(rasterizer.configure(kW, kH));
		gbuffer.resize(kW, kH);
	}
	void render(const std::vector<float> &identity, const synth::SyntheticFrame &f, const Appearance &a, OwnedImage &out)
	{
		IdentityVector u = IdentityVector::Zero();
		for (std::size_t i = 0; i < identity.size(); ++i)
			u(static_cast<int>(i)) = identity[i];
		FitResult pose;
		pose.rotation = rotationFromEuler(f.pose.yawDeg, f.pose.pitchDeg, f.pose.rollDeg);
		pose.translation = f.pose.translation;
		pose.focalPx = 600.0f;
		posed.pose(u, f.expression, pose);
		rasterizer.rasterize(posed.view(), PosedFace::camera(pose, kW, kH), gbuffer);
		std::fill(out.data(), out.data() + out.bytes().size(), std::uint8_t { 96 });
		renderShaded(gbuffer, a, out.view());
	}
};

TEST(FaceAppearance, RenderedFaceIsReproducedAbove35Db)
{
	const auto model = loadModel();
	if (!model)
		GTEST_SKIP() << kFaceModel << " not built";
	synth::FaceSynth synth(*model, 21);
	synth.newPerson();
	synth::PerformanceSettings ps;
	const Appearance truth = knownAppearance();
	FaceRenderer renderer(*model);
	AppearanceEstimator estimator;
	ASSERT_TRUE(estimator.configure({}));
	OwnedImage frame(PixelFormat::Bgr888, kW, kH), again(PixelFormat::Bgr888, kW, kH);
	const auto frames = synth.performance(3, ps);
	for (const auto &f : frames) {
		renderer.render(synth.identity(), f, truth, frame);
		ASSERT_TRUE(estimator.addFrame(frame.view(), renderer.gbuffer));
	}
	auto estimated = estimator.solve();
	ASSERT_TRUE(estimated) << estimated.status().message();
	// Re-render the last frame with the estimate: the face must come back.
	copyImage(frame.view(), again.view());
	renderShaded(renderer.gbuffer, *estimated, again.view());
	const double psnr = psnrInside(frame.view(), again.view(), renderer.gbuffer);
	std::printf("re-render of a synthetic face: %.1f dB inside the face\n", psnr);
	EXPECT_GE(psnr, 35.0);
}

class FitStageTest : public ::testing::Test
{
protected:
	void SetUp() override
	{
		model_ = loadModel();
		if (!model_)
			GTEST_SKIP() << kFaceModel << " not built";
	}
	std::unique_ptr<FaceModel> model_;
};

TEST_F(FitStageTest, CalibratesEstimatesTheAppearanceThenAllocatesNothing)
{
	const FaceModel &model = *model_;
	synth::FaceSynth synth(model, 33);
	synth.newPerson();
	synth::PerformanceSettings ps;
	ps.maxYawDeg = 15.0f, ps.maxPitchDeg = 10.0f;
	const Appearance truth = knownAppearance();
	FaceRenderer renderer(model);
	FitStage stage(loadModel());
	PipelineSettings settings;
	settings.width = kW, settings.height = kH, settings.fps = 30.0;
	ASSERT_TRUE(stage.configure(settings));
	OwnedImage image(PixelFormat::Bgr888, kW, kH);
	Frame frame;
	frame.image = image.view();
	FrameContext ctx;
	ctx.frame = &frame;
	const auto frames = synth.performance(120, ps);
	long before = 0;
	for (std::size_t i = 0; i < frames.size(); ++i) {
		renderer.render(synth.identity(), frames[i], truth, image);
		frame.sequence = i;
		ctx.face.found = true;
		ctx.face.landmarks = frames[i].landmarks;
		if (i == 80)
			before = test::allocationCount();
		stage.process(ctx);
		ASSERT_TRUE(ctx.fit.valid) << "frame " << i;
	}
	EXPECT_EQ(test::allocationCount() - before, 0) << "after calibration and appearance";
	StageCounter c[3];
	ASSERT_EQ(stage.counters(c, 3), 3);
	EXPECT_EQ(c[0].value, 120); // fits
	EXPECT_EQ(c[1].value, 1); // calibrations
	EXPECT_EQ(c[2].value, 1); // appearances
	ASSERT_NE(ctx.appearance, nullptr);
	// The estimate from fitted (not exact) geometry still re-renders the face closely.
	PosedFace posed;
	ASSERT_TRUE(posed.configure(model));
	posed.pose(stage.fitter().identity(), ctx.fit.expression, ctx.fit);
	render::Rasterizer rasterizer;
	ASSERT_TRUE(rasterizer.configure(kW, kH));
	render::GBuffer g;
	g.resize(kW, kH);
	rasterizer.rasterize(posed.view(), PosedFace::camera(ctx.fit, kW, kH), g);
	OwnedImage again(PixelFormat::Bgr888, kW, kH);
	copyImage(image.view(), again.view());
	renderShaded(g, *ctx.appearance, again.view());
	const double psnr = psnrInside(image.view(), again.view(), g);
	std::printf("fit stage: appearance from fitted geometry re-renders at %.1f dB\n", psnr);
	EXPECT_GE(psnr, 25.0);

	// Gone for more than 2 s: the next face is calibrated afresh.
	ctx.face.found = false;
	for (int i = 0; i < 61; ++i)
		stage.process(ctx);
	EXPECT_FALSE(ctx.fit.valid);
	synth.newPerson();
	for (const auto &f : synth.performance(31, ps)) {
		renderer.render(synth.identity(), f, truth, image);
		ctx.face.found = true;
		ctx.face.landmarks = f.landmarks;
		stage.process(ctx);
	}
	stage.counters(c, 3);
	EXPECT_EQ(c[1].value, 2);
}

// A worker that runs its job when the test says: the stage must go on without the appearance
// meanwhile, take it when done, and drop it when the person left during the solve.
class ManualWorker final : public Worker
{
public:
	bool post(void (*job)(void *), void *arg) noexcept override
	{
		if (job_)
			return false;
		job_ = job, arg_ = arg;
		++posted;
		return true;
	}
	bool busy() const noexcept override { return job_ != nullptr; }
	void wait() noexcept override { finish(); }
	void finish() noexcept
	{
		if (job_)
			job_(arg_);
		job_ = nullptr;
	}
	int posted = 0;

private:
	void (*job_)(void *) = nullptr;
	void *arg_ = nullptr;
};

TEST_F(FitStageTest, TheAppearanceIsSolvedOnTheWorkerAndTakenWhenDone)
{
	synth::FaceSynth synth(*model_, 33);
	synth.newPerson();
	synth::PerformanceSettings ps;
	ps.maxYawDeg = 15.0f, ps.maxPitchDeg = 10.0f;
	FaceRenderer renderer(*model_);
	ManualWorker worker;
	FitStageSettings fs;
	fs.worker = &worker;
	FitStage stage(loadModel(), fs);
	PipelineSettings settings;
	settings.width = kW, settings.height = kH, settings.fps = 30.0;
	ASSERT_TRUE(stage.configure(settings));
	OwnedImage image(PixelFormat::Bgr888, kW, kH);
	Frame frame;
	frame.image = image.view();
	FrameContext ctx;
	ctx.frame = &frame;
	const auto frames = synth.performance(90, ps);
	std::size_t i = 0;
	const auto feed = [&](bool face) {
		renderer.render(synth.identity(), frames[i % frames.size()], knownAppearance(), image);
		ctx.face.found = face;
		ctx.face.landmarks = frames[i % frames.size()].landmarks;
		stage.process(ctx);
		++i;
	};
	while (worker.posted == 0 && i < 80)
		feed(true);
	ASSERT_EQ(worker.posted, 1) << "the solve went to the worker";
	for (int k = 0; k < 5; ++k) { // it is still solving: frames go on without an appearance
		feed(true);
		EXPECT_EQ(ctx.appearance, nullptr);
	}
	worker.finish();
	feed(true);
	ASSERT_NE(ctx.appearance, nullptr) << "taken on the next frame";
	StageCounter c[3];
	stage.counters(c, 3);
	EXPECT_EQ(c[2].value, 1);

	// Someone new, and gone again while their appearance is solved: theirs is not used.
	for (int k = 0; k < 61; ++k)
		feed(false);
	synth.newPerson();
	while (worker.posted == 1 && i < 400)
		feed(true);
	ASSERT_EQ(worker.posted, 2);
	for (int k = 0; k < 61; ++k)
		feed(false);
	worker.finish();
	feed(false);
	EXPECT_EQ(ctx.appearance, nullptr);
	stage.counters(c, 3);
	EXPECT_EQ(c[2].value, 1) << "the solve of a person who left is dropped";
}

TEST_F(FitStageTest, RefusesBadSettingsByName)
{
	FitStage stage(loadModel());
	PipelineSettings settings;
	settings.width = kW, settings.height = kH, settings.fps = 0.0;
	Status s = stage.configure(settings);
	ASSERT_FALSE(s);
	EXPECT_NE(s.message().find("frame rate"), std::string::npos);
	FitStage none(nullptr);
	settings.fps = 30.0;
	EXPECT_FALSE(none.configure(settings));
}

} // namespace
} // namespace moodcam::fit
