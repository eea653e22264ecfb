// composite/ benchmarks: one frame's composition (posing both meshes, the layers, the blend) on the
// CPU reference and on GLES, and our Laplacian blend against OpenCV's MultiBandBlender on the
// same layers (time, and the difference of their outputs as a counter).
#include "core/composite/cpu_layers.hpp"
#include "core/composite/face_layers.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cpu_compositor.hpp"
#include "platform/vision/laplacian_blend.hpp"
#if MOODCAM_HAVE_GLES
#include "platform/gles/gles_compositor.hpp"
#endif

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/stitching/detail/blenders.hpp>

#include <cmath>
#include <memory>

namespace moodcam::composite {
namespace {

constexpr const char *kFaceModel = MOODCAM_MODEL_DIR "/face_model.mcm";
constexpr int kLevels = 5;

const fit::FaceModel *faceModel()
{
	static const std::unique_ptr<fit::FaceModel> model = []() -> std::unique_ptr<fit::FaceModel> {
		auto file = nn::ModelFile::readFile(kFaceModel);
		auto m = file ? fit::FaceModel::load(*file) : Result<fit::FaceModel>(file.status());
		return m ? std::make_unique<fit::FaceModel>(std::move(*m)) : nullptr;
	}();
	return model.get();
}

// A call-like frame: the face about 45 % of the frame's height, a smile mapped onto a talking mouth.
struct Scene {
	cv::Mat frame;
	fit::Appearance appearance;
	transform::TransformResult transform;
	FaceLayerBuilder builder;
	FaceLayers layers;
	bool ok = false;

	Scene(int width, int height)
	{
		const fit::FaceModel *model = faceModel();
		if (!model || !builder.configure(*model, { width, height, kLevels }))
			return;
		frame.create(height, width, CV_8UC3);
		cv::RNG rng(7);
		rng.fill(frame, cv::RNG::UNIFORM, 40, 220);
		cv::GaussianBlur(frame, frame, cv::Size(0, 0), 3.0);
		appearance.textureSize = 64;
		appearance.albedo.assign(3 * 64 * 64, 0.6f);
		appearance.lighting.row(0).setConstant(3.5449077f);
		appearance.lighting.row(2).setConstant(-0.8f);
		appearance.valid = true;
		transform.valid = true;
		transform.delayFrames = 1;
		transform.rotation = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal();
		transform.translation = Eigen::Vector3f(0.0f, 2.0f, 55.0f);
		transform.focalPx = 1.1f * static_cast<float>(height); // the face ≈ 45 % of the height
		transform.source(model->expressionIndex("jawOpen")) = 0.25f;
		transform.expression = transform.source;
		transform.expression(model->expressionIndex("mouthSmile_L")) = 0.9f;
		transform.expression(model->expressionIndex("mouthSmile_R")) = 0.9f;
		transform.expression(model->expressionIndex("cheekSquint_L")) = 0.5f;
		transform.expression(model->expressionIndex("cheekSquint_R")) = 0.5f;
		ok = builder.build(fit::IdentityVector::Zero(), transform, appearance, 1, 1.0f, layers);
	}

	ImageView view(cv::Mat &m) const
	{
		ImageView v;
		v.planes[0] = m.data;
		v.strides[0] = m.step[0];
		v.width = m.cols;
		v.height = m.rows;
		return v;
	}
};

void setRegionCounters(benchmark::State &state, const Scene &s)
{
	state.counters["region_px"] = static_cast<double>(s.layers.region.width) * s.layers.region.height;
}

// Posing both meshes and placing the region: the CPU work every compositor needs.
void buildLayers(benchmark::State &state)
{
	Scene s(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
	if (!s.ok) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	for (auto _ : state) {
		benchmark::DoNotOptimize(s.builder.build(fit::IdentityVector::Zero(), s.transform, s.appearance, 1, 1.0f, s.layers));
	}
}
BENCHMARK(buildLayers)->Name("composite/build_layers")->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMillisecond);

void runCompositor(benchmark::State &state, Compositor &compositor)
{
	Scene s(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
	if (!s.ok) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	if (Status st = compositor.configure({ s.frame.cols, s.frame.rows, kLevels }); !st) {
		state.SkipWithError(st.message().c_str());
		return;
	}
	cv::Mat out = s.frame.clone();
	for (auto _ : state) {
		s.frame.copyTo(out);
		if (!compositor.compose(s.layers, s.view(out))) {
			state.SkipWithError(compositor.lastError());
			return;
		}
	}
	setRegionCounters(state, s);
}

void composeCpu(benchmark::State &state)
{
	auto compositor = makeCpuCompositor();
	runCompositor(state, *compositor);
}
BENCHMARK(composeCpu)->Name("composite/cpu")->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMillisecond);

#if MOODCAM_HAVE_GLES
void composeGles(benchmark::State &state)
{
	auto context = EglContext::open(EglPlatform::Auto);
	if (!context) {
		state.SkipWithError(context.status().message().c_str());
		return;
	}
	GlesCompositor compositor(std::move(*context));
	runCompositor(state, compositor);
}
BENCHMARK(composeGles)->Name("composite/gles")->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMillisecond);
#endif

// The layers of the 1280×720 scene, drawn once: D and M for ours, C = S + D and S with their
// masks for MultiBandBlender.
struct BlendInputs {
	cv::Mat layers; // CV_32FC4 region
	cv::Mat source, composed; // CV_8UC3 region
	cv::Mat mask; // CV_8U region, 255 where M = 1
	bool ok = false;
};

const BlendInputs &blendInputs()
{
	static const BlendInputs inputs = [] {
		BlendInputs b;
		Scene s(1280, 720);
		CpuLayers layers;
		if (!s.ok || !layers.configure({ 1280, 720, kLevels }))
			return b;
		layers.draw(s.layers, s.view(s.frame));
		const PixelRect &r = s.layers.region;
		b.layers = cv::Mat(r.height, r.width, CV_32FC4, const_cast<float *>(layers.data())).clone();
		b.source = s.frame(cv::Rect(r.x, r.y, r.width, r.height)).clone();
		b.composed.create(r.height, r.width, CV_8UC3);
		b.mask.create(r.height, r.width, CV_8U);
		for (int y = 0; y < r.height; ++y)
			for (int x = 0; x < r.width; ++x) {
				const cv::Vec4f d = b.layers.at<cv::Vec4f>(y, x);
				for (int c = 0; c < 3; ++c)
					b.composed.at<cv::Vec3b>(y, x)[c] =
						cv::saturate_cast<uchar>(b.source.at<cv::Vec3b>(y, x)[c] + 255.0f * d[c]);
				b.mask.at<uchar>(y, x) = d[3] > 0.5f ? 255 : 0;
			}
		b.ok = true;
		return b;
	}();
	return inputs;
}

cv::Mat oursBlended(const BlendInputs &in, LaplacianBlender &blender, cv::Mat &result)
{
	blender.blend(in.layers, result);
	cv::Mat out(in.source.size(), CV_8UC3);
	for (int y = 0; y < out.rows; ++y)
		for (int x = 0; x < out.cols; ++x)
			for (int c = 0; c < 3; ++c)
				out.at<cv::Vec3b>(y, x)[c] =
					cv::saturate_cast<uchar>(in.source.at<cv::Vec3b>(y, x)[c] + 255.0f * result.at<cv::Vec3f>(y, x)[c]);
	return out;
}

cv::Mat multiBandBlended(const BlendInputs &in)
{
	cv::detail::MultiBandBlender blender(false, kLevels - 1);
	blender.prepare(cv::Rect(0, 0, in.source.cols, in.source.rows));
	cv::Mat inverse = 255 - in.mask, composed16, source16;
	in.composed.convertTo(composed16, CV_16SC3);
	in.source.convertTo(source16, CV_16SC3);
	blender.feed(composed16, in.mask, cv::Point(0, 0));
	blender.feed(source16, inverse, cv::Point(0, 0));
	cv::Mat out, outMask;
	blender.blend(out, outMask);
	out.convertTo(out, CV_8UC3);
	return out;
}

void blendOurs(benchmark::State &state)
{
	const BlendInputs &in = blendInputs();
	if (!in.ok) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	LaplacianBlender blender;
	blender.configure(in.layers.cols, in.layers.rows, kLevels);
	cv::Mat result(in.layers.size(), CV_32FC3);
	for (auto _ : state) {
		blender.blend(in.layers, result);
		benchmark::DoNotOptimize(result.data);
	}
	const cv::Mat ours = oursBlended(in, blender, result), theirs = multiBandBlended(in);
	cv::Mat diff;
	cv::absdiff(ours, theirs, diff);
	const cv::Scalar mean = cv::mean(diff);
	state.counters["vs_multiband_mean_abs"] = (mean[0] + mean[1] + mean[2]) / 3.0;
	state.counters["vs_multiband_psnr_db"] = cv::PSNR(ours, theirs);
	state.counters["region_px"] = static_cast<double>(in.layers.total());
}
BENCHMARK(blendOurs)->Name("composite/blend_ours")->Unit(benchmark::kMillisecond);

void blendMultiBand(benchmark::State &state)
{
	const BlendInputs &in = blendInputs();
	if (!in.ok) {
		state.SkipWithError("face_model.mcm missing (build natively)");
		return;
	}
	for (auto _ : state)
		benchmark::DoNotOptimize(multiBandBlended(in).data);
	state.counters["region_px"] = static_cast<double>(in.layers.total());
}
BENCHMARK(blendMultiBand)->Name("composite/blend_opencv_multiband")->Unit(benchmark::kMillisecond);

} // namespace
} // namespace moodcam::composite
