// transform/ benchmarks: the generator G as int8 (every kernel path) and as an Eigen float MLP,
// the Eq. 6 lip QP, and the whole "transform" stage per frame, on held-out synthetic speech.
#include "core/fit/face_model.hpp"
#include "core/transform/transform_stage.hpp"
#include "tools/train/expression_data.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace moodcam {
namespace {

constexpr const char *kFaceModel = MOODCAM_MODEL_DIR "/face_model.mcm";
constexpr const char *kMaps = MOODCAM_MODEL_DIR "/expression_maps.mcm";

struct Assets {
	std::unique_ptr<fit::FaceModel> model;
	std::unique_ptr<nn::ModelFile> maps;
	std::vector<fit::ExpressionVector> speech; // a held-out neutral clip
};

const Assets *assets()
{
	static const std::unique_ptr<Assets> a = []() -> std::unique_ptr<Assets> {
		auto file = nn::ModelFile::readFile(kFaceModel);
		auto maps = nn::ModelFile::readFile(kMaps);
		if (!file || !maps)
			return nullptr;
		auto m = fit::FaceModel::load(*file);
		auto synth = train::ExpressionSynth::create(train::ictShapeNames());
		if (!m || !synth)
			return nullptr;
		auto out = std::make_unique<Assets>();
		out->model = std::make_unique<fit::FaceModel>(std::move(*m));
		out->maps = std::make_unique<nn::ModelFile>(std::move(*maps));
		out->speech = synth->generate(Expression::Neutral, 300, 424242).frames;
		return out;
	}();
	return a.get();
}

void generatorInt8(benchmark::State &state, const nn::KernelSet *kernels)
{
	const Assets *a = assets();
	if (!a || !kernels) {
		state.SkipWithError(!a ? "expression_maps.mcm or face_model.mcm missing (build natively)" : "kernel path not on this CPU");
		return;
	}
	auto g = nn::MlpS8::load(*a->maps, "happy.g", fit::kNumExpressions, fit::kNumExpressions, *kernels);
	if (!g) {
		state.SkipWithError(g.status().message().c_str());
		return;
	}
	fit::ExpressionVector out;
	std::size_t i = 0;
	for (auto _ : state) {
		g->run(a->speech[i].data(), out.data());
		benchmark::DoNotOptimize(out.data());
		i = (i + 1) % a->speech.size();
	}
}
BENCHMARK_CAPTURE(generatorInt8, best, &nn::bestKernels())->Name("transform/g_int8")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(generatorInt8, reference, &nn::referenceKernels())->Name("transform/g_int8_reference")->Unit(benchmark::kMicrosecond);

// The same network in float through Eigen (weights dequantised from the bundle, its logit skip
// kept), the speed baseline.
void generatorFloat(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("expression_maps.mcm or face_model.mcm missing (build natively)");
		return;
	}
	std::vector<nn::MlpLayerF32> layers;
	for (int l = 0; l < 4; ++l) {
		const std::string p = "happy.g.l" + std::to_string(l);
		const nn::Tensor *w = a->maps->find(p + ".weight");
		auto scale = nn::readFloats(*a->maps, p + ".weight_scale", { w->shape[0] });
		auto bias = nn::readFloats(*a->maps, p + ".bias", { w->shape[0] });
		nn::MlpLayerF32 layer { w->shape[1], w->shape[0], {}, *bias };
		const auto q = w->as<std::int8_t>();
		for (std::size_t k = 0; k < q.size(); ++k)
			layer.weight.push_back((*scale)[k / layer.inputs] * q[k]);
		layers.push_back(std::move(layer));
	}
	auto net = nn::MlpF32::create(std::move(layers), "happy G", a->maps->find("happy.g.logit_skip") != nullptr);
	fit::ExpressionVector out;
	std::size_t i = 0;
	for (auto _ : state) {
		net->run(a->speech[i].data(), out.data());
		benchmark::DoNotOptimize(out.data());
		i = (i + 1) % a->speech.size();
	}
}
BENCHMARK(generatorFloat)->Name("transform/g_float_eigen")->Unit(benchmark::kMicrosecond);

// Eq. 6 for one frame: the blended G outputs pulled to the tracked lips, warm-started from the
// previous frame's v* as the stage does.
void lipQp(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("expression_maps.mcm or face_model.mcm missing (build natively)");
		return;
	}
	auto mapper = transform::ExpressionMapper::load(*a->maps, nn::bestKernels());
	transform::TemporalTransform t;
	transform::TemporalSettings s;
	s.followSource = transform::eyeMovementShapes(*a->model);
	if (!mapper || !t.configure(transform::lipBasis(*a->model), s)) {
		state.SkipWithError("mapper or transform failed to load");
		return;
	}
	std::vector<fit::ExpressionVector> mapped(a->speech.size());
	for (std::size_t i = 0; i < mapped.size(); ++i) {
		float c = 0.0f;
		mapper->map(Expression::Neutral, Expression::Happy, a->speech[i], mapped[i], c);
	}
	fit::ExpressionVector out = fit::ExpressionVector::Zero();
	std::size_t i = 0;
	double iterations = 0.0;
	for (auto _ : state) {
		iterations += t.solve(mapped[i], a->speech[i], fit::ExpressionVector::Zero(), out).iterations;
		benchmark::DoNotOptimize(out.data());
		i = (i + 1) % mapped.size();
	}
	state.counters["newton_steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}
BENCHMARK(lipQp)->Name("transform/lip_qp")->Unit(benchmark::kMicrosecond);

// The stage per frame: G (and D) for the target, the window, the QP.
void stageFrame(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("expression_maps.mcm or face_model.mcm missing (build natively)");
		return;
	}
	auto mapper = transform::ExpressionMapper::load(*a->maps, nn::bestKernels());
	if (!mapper) {
		state.SkipWithError(mapper.status().message().c_str());
		return;
	}
	transform::TransformStageSettings s;
	s.temporal.followSource = transform::eyeMovementShapes(*a->model);
	transform::TransformStage stage(std::make_unique<transform::ExpressionMapper>(std::move(*mapper)), transform::lipBasis(*a->model),
					s);
	PipelineSettings ps;
	ps.width = 1280;
	ps.height = 720;
	ps.target = Expression::Happy;
	if (!stage.configure(ps)) {
		state.SkipWithError("configure failed");
		return;
	}
	FrameContext ctx;
	ctx.fit.valid = true;
	std::size_t i = 0;
	for (auto _ : state) {
		ctx.fit.expression = a->speech[i];
		stage.process(ctx);
		benchmark::DoNotOptimize(ctx.transform.expression.data());
		i = (i + 1) % a->speech.size();
	}
}
BENCHMARK(stageFrame)->Name("transform/stage_frame")->Unit(benchmark::kMicrosecond);

} // namespace
} // namespace moodcam
