// fit/ benchmarks: one tracked frame of the 3D fit, a calibration frame, the lip-sized box QP, and
// the appearance estimate (once per person) from three rendered frames.
#include "core/base/owned_image.hpp"
#include "core/fit/appearance.hpp"
#include "core/fit/box_qp.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/fit/posed_face.hpp"
#include "tools/synth/synthetic_face.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace moodcam {
namespace {

constexpr const char *kFaceModel = MOODCAM_MODEL_DIR "/face_model.mcm";

const fit::FaceModel *faceModel()
{
	static const std::unique_ptr<fit::FaceModel> model = []() -> std::unique_ptr<fit::FaceModel> {
		auto file = nn::ModelFile::readFile(kFaceModel);
		if (!file)
			return nullptr;
		auto m = fit::FaceModel::load(*file);
		return m ? std::make_unique<fit::FaceModel>(std::move(*m)) : nullptr;
	}();
	return model.get();
}

// A synthetic person's 2 s performance (1 px noise), the fitter calibrated on its first second.
void trackedFrame(benchmark::State &state)
{
	const fit::FaceModel *model = faceModel();
	if (!model) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	synth::FaceSynth synth(*model, 5);
	synth.newPerson();
	const synth::PerformanceSettings ps;
	const auto frames = synth.performance(60, ps);
	fit::FaceFitter fitter;
	if (!fitter.configure(*model, {}, ps.width, ps.height)) {
		state.SkipWithError("configure failed");
		return;
	}
	fit::FitResult r;
	for (int i = 0; i < 30; ++i)
		fitter.fit(frames[i].landmarks, r);
	std::size_t i = 30;
	for (auto _ : state) {
		fitter.fit(frames[i].landmarks, r);
		benchmark::DoNotOptimize(r.expression.data());
		i = i + 1 < frames.size() ? i + 1 : 30;
	}
	state.counters["reprojection_px"] = r.meanErrorPx;
}
BENCHMARK(trackedFrame)->Name("fit/tracked_frame")->Unit(benchmark::kMicrosecond);

// A frame of the first second: identity and every candidate focal length as well.
void calibrationFrame(benchmark::State &state)
{
	const fit::FaceModel *model = faceModel();
	if (!model) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	synth::FaceSynth synth(*model, 6);
	synth.newPerson();
	const synth::PerformanceSettings ps;
	const auto frames = synth.performance(30, ps);
	fit::FaceFitter fitter;
	if (!fitter.configure(*model, {}, ps.width, ps.height)) {
		state.SkipWithError("configure failed");
		return;
	}
	fit::FitResult r;
	std::size_t i = 0;
	for (auto _ : state) {
		if (i == 0)
			fitter.reset();
		fitter.fit(frames[i].landmarks, r);
		i = (i + 1) % 20; // stays within the 30 calibration frames
	}
}
BENCHMARK(calibrationFrame)->Name("fit/calibration_frame")->Unit(benchmark::kMillisecond);

// The pose + expression step's problem size: 59 unknowns, 6 free and 53 boxed.
void boxQp59(benchmark::State &state)
{
	std::mt19937 rng(1);
	std::normal_distribution<float> n01;
	Eigen::Matrix<float, 59, 59> a;
	for (int i = 0; i < 59; ++i)
		for (int j = 0; j < 59; ++j)
			a(i, j) = n01(rng);
	const Eigen::Matrix<float, 59, 59> h = a.transpose() * a + Eigen::Matrix<float, 59, 59>::Identity();
	Eigen::Matrix<float, 59, 1> g, lo, hi;
	for (int i = 0; i < 59; ++i) {
		g(i) = 5.0f * n01(rng);
		lo(i) = i < 6 ? -1e30f : 0.0f;
		hi(i) = i < 6 ? 1e30f : 1.0f;
	}
	for (auto _ : state) {
		Eigen::Matrix<float, 59, 1> x = Eigen::Matrix<float, 59, 1>::Zero();
		const fit::BoxQpResult r = fit::solveBoxQp<59>(h, g, lo, hi, x);
		benchmark::DoNotOptimize(x.data());
		state.counters["iterations"] = r.iterations;
	}
}
BENCHMARK(boxQp59)->Name("fit/box_qp_59")->Unit(benchmark::kMicrosecond);

// Appearance once per person: three 640×480 frames of a rendered face, then the solve.
void appearanceInit(benchmark::State &state)
{
	const fit::FaceModel *model = faceModel();
	if (!model) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	synth::FaceSynth synth(*model, 7);
	synth.newPerson();
	const synth::PerformanceSettings ps;
	const auto frames = synth.performance(3, ps);
	fit::PosedFace posed;
	render::Rasterizer rasterizer;
	if (!posed.configure(*model) || !rasterizer.configure(ps.width, ps.height)) {
		state.SkipWithError("configure failed");
		return;
	}
	std::vector<render::GBuffer> gbuffers(3);
	std::vector<OwnedImage> images;
	fit::Appearance skin;
	skin.textureSize = 64;
	skin.albedo.assign(3 * 64 * 64, 0.6f);
	skin.lighting.setZero();
	skin.lighting.row(0).setConstant(3.0f);
	skin.lighting.row(2).setConstant(-1.0f);
	skin.valid = true;
	const fit::IdentityVector u = synth.identityVector();
	for (int k = 0; k < 3; ++k) {
		fit::FitResult pose;
		pose.rotation = fit::rotationFromEuler(frames[k].pose.yawDeg, frames[k].pose.pitchDeg, frames[k].pose.rollDeg);
		pose.translation = frames[k].pose.translation;
		pose.focalPx = ps.focalPx;
		posed.pose(u, frames[k].expression, pose);
		gbuffers[k].resize(ps.width, ps.height);
		rasterizer.rasterize(posed.view(), fit::PosedFace::camera(pose, ps.width, ps.height), gbuffers[k]);
		images.emplace_back(PixelFormat::Bgr888, ps.width, ps.height);
		fit::renderShaded(gbuffers[k], skin, images.back().view());
	}
	fit::AppearanceEstimator estimator;
	if (!estimator.configure({})) {
		state.SkipWithError("configure failed");
		return;
	}
	for (auto _ : state) {
		estimator.reset();
		for (int k = 0; k < 3; ++k)
			if (!estimator.addFrame(images[k].view(), gbuffers[k]))
				state.SkipWithError("addFrame failed");
		auto a = estimator.solve();
		benchmark::DoNotOptimize(a);
	}
}
BENCHMARK(appearanceInit)->Name("fit/appearance_init_3_frames")->Unit(benchmark::kMillisecond);

// Posing and rasterizing the whole face mesh (9,409 vertices, 18,460 triangles) at 640×480.
void poseAndRasterize(benchmark::State &state)
{
	const fit::FaceModel *model = faceModel();
	if (!model) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	fit::PosedFace posed;
	render::Rasterizer rasterizer;
	if (!posed.configure(*model) || !rasterizer.configure(640, 480)) {
		state.SkipWithError("configure failed");
		return;
	}
	render::GBuffer g;
	g.resize(640, 480);
	fit::FitResult pose;
	pose.rotation = fit::rotationFromEuler(10.0f, 5.0f, 0.0f);
	pose.translation = Eigen::Vector3f(0.0f, 0.0f, 50.0f);
	pose.focalPx = 600.0f;
	fit::ExpressionVector v = fit::ExpressionVector::Zero();
	v(model->expressionIndex("jawOpen")) = 0.4f;
	for (auto _ : state) {
		posed.pose(fit::IdentityVector::Zero(), v, pose);
		rasterizer.rasterize(posed.view(), fit::PosedFace::camera(pose, 640, 480), g);
		benchmark::DoNotOptimize(g.depth.data());
	}
}
BENCHMARK(poseAndRasterize)->Name("fit/pose_and_rasterize_640x480")->Unit(benchmark::kMillisecond);

} // namespace
} // namespace moodcam
