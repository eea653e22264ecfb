// moodcam-mapping-report: scores the trained expression mappings on held-out synthetic speech
// against the paper's linear baseline (Eq. 7), and plots one mouth weight over time (Fig. 8).
#include "core/fit/face_model.hpp"
#include "core/nn/model_file.hpp"
#include "tools/train/line_plot.hpp"
#include "tools/train/mapping_evaluation.hpp"

#include <cstdio>
#include <string>

using namespace moodcam;

namespace {

[[noreturn]] void die(const std::string &message, int code = 1)
{
	std::fprintf(stderr, "moodcam-mapping-report: error: %s\n", message.c_str());
	std::exit(code);
}

struct Args {
	std::string maps = "expression_maps.mcm";
	std::string faceModel = "face_model.mcm";
	std::string plot; // Fig. 8-like PNG
	Expression plotTarget = Expression::Happy;
	std::string plotShape = "jawOpen";
	int sequences = 20;
};

// Held-out data: seeds far from the trainer's (0 .. 40·7) and the classifier's.
constexpr std::uint64_t kTestSeed = 900000, kClassifierSeed = 800000;

void plotFigure8(transform::ExpressionMapper &mapper, const transform::LipBasis &basis, const train::ExpressionSynth &synth, const Args &a,
		 int shape)
{
	const train::ExpressionSequence seq = synth.generate(Expression::Neutral, 150, kTestSeed + 999);
	transform::TemporalSettings perFrame;
	perFrame.windowRadius = 0;
	perFrame.lipWeight = 0.0f;
	transform::TemporalSettings lip = perFrame, smooth;
	lip.lipWeight = smooth.lipWeight;
	const auto run = [&](const transform::TemporalSettings &s) {
		return train::mapSequence(mapper, basis, s, train::MappingMethod::CycleGan, Expression::Neutral, a.plotTarget, seq);
	};
	const train::MappedSequence cg = run(perFrame), cgLip = run(lip), full = run(smooth);
	std::vector<float> x;
	train::PlotSeries tracked { "tracking", {}, { 60, 160, 60 } }, g { "cg", {}, { 200, 90, 30 } },
		gl { "lip+cg", {}, { 190, 170, 20 } }, gls { "lip+smooth", {}, { 40, 40, 210 } };
	for (std::size_t t = 0; t < seq.frames.size(); ++t) {
		x.push_back(static_cast<float>(t));
		tracked.y.push_back(seq.frames[t](shape));
		g.y.push_back(cg.mapped[t](shape));
		gl.y.push_back(cgLip.mapped[t](shape));
		// Frame t's smoothed value comes out one frame later; the last frame has none.
		gls.y.push_back(t < full.mapped.size() ? full.mapped[t](shape) : NAN);
	}
	train::PlotSettings ps;
	ps.title = std::string("neutral -> ") + expressionName(a.plotTarget) + ": weight of " + a.plotShape + " over one held-out clip";
	ps.xLabel = "frame (30 fps)";
	ps.yLabel = "weight";
	if (Status s = train::writePng(a.plot, train::linePlot(x, { tracked, g, gl, gls }, ps)); !s)
		die(s.message());
	std::printf("wrote %s\n", a.plot.c_str());
}

} // namespace

int main(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		if (i + 1 >= argc)
			die("usage: moodcam-mapping-report --maps expression_maps.mcm --face-model face_model.mcm [--plot FIG.png]"
			    " [--plot-target happy] [--plot-shape jawOpen] [--sequences N]",
			    2);
		const std::string v = argv[++i];
		if (k == "--maps")
			a.maps = v;
		else if (k == "--face-model")
			a.faceModel = v;
		else if (k == "--plot")
			a.plot = v;
		else if (k == "--plot-target") {
			if (!parseExpression(v.c_str(), a.plotTarget))
				die("unknown expression '" + v + "'", 2);
		} else if (k == "--plot-shape")
			a.plotShape = v;
		else if (k == "--sequences")
			a.sequences = std::max(1, std::atoi(v.c_str()));
		else
			die("unknown option '" + k + "'", 2);
	}
	auto mapsFile = nn::ModelFile::readFile(a.maps);
	if (!mapsFile)
		die(mapsFile.status().message());
	auto mapper = transform::ExpressionMapper::load(*mapsFile, nn::bestKernels());
	if (!mapper)
		die(mapper.status().message());
	auto modelFile = nn::ModelFile::readFile(a.faceModel);
	if (!modelFile)
		die(modelFile.status().message());
	auto model = fit::FaceModel::load(*modelFile);
	if (!model)
		die(model.status().message());
	auto synth = train::ExpressionSynth::create(model->expressionNames);
	if (!synth)
		die(synth.status().message());
	const transform::LipBasis basis = transform::lipBasis(*model);
	transform::TemporalSettings temporal;
	temporal.followSource = transform::eyeMovementShapes(*model);

	std::vector<Expression> domains { Expression::Neutral };
	for (int t = 1; t < kNumTargetExpressions; ++t)
		if (mapper->has(static_cast<Expression>(t)))
			domains.push_back(static_cast<Expression>(t));
	const train::DomainClassifier classifier = train::trainDomainClassifier(*synth, domains, 20, 300, kClassifierSeed);
	std::vector<train::ExpressionSequence> test;
	for (int i = 0; i < a.sequences; ++i)
		test.push_back(synth->generate(Expression::Neutral, 300, kTestSeed + static_cast<std::uint64_t>(i)));
	std::printf("%d held-out neutral clips of 10 s; classifier over %zu domains\n", a.sequences, domains.size());
	std::printf("%-10s | %-28s | %-28s\n", "target", "CycleGAN + lip + window", "linear (Eq. 7) + lip");
	std::printf("%-10s | %8s %8s %10s | %8s %8s %10s | %10s\n", "", "target%", "lip mm", "jitter", "target%", "lip mm", "jitter",
		    "src jitter");
	for (std::size_t d = 1; d < domains.size(); ++d) {
		const auto ours = train::scoreMapping(*mapper, basis, temporal, classifier, train::MappingMethod::CycleGan,
						      Expression::Neutral, domains[d], test);
		const auto linear = train::scoreMapping(*mapper, basis, temporal, classifier, train::MappingMethod::Linear,
							Expression::Neutral, domains[d], test);
		std::printf("%-10s | %7.1f%% %8.3f %10.5f | %7.1f%% %8.3f %10.5f | %10.5f\n", expressionName(domains[d]),
			    100 * ours.labelledTarget, ours.lipErrorMm, ours.jitter, 100 * linear.labelledTarget, linear.lipErrorMm,
			    linear.jitter, ours.sourceJitter);
	}
	if (!a.plot.empty()) {
		const int shape = model->expressionIndex(a.plotShape);
		if (shape < 0)
			die("the face model has no shape '" + a.plotShape + "'", 2);
		if (!mapper->has(a.plotTarget))
			die(std::string("the maps have no ") + expressionName(a.plotTarget) + " mapping", 2);
		plotFigure8(*mapper, basis, *synth, a, shape);
	}
	return 0;
}
