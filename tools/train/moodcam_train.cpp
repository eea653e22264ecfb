// moodcam-train: trains the expression mappings (one CycleGAN pair per target) and writes them,
// quantised to int8, into the box's expression_maps.mcm, with a loss plot per target.
//
// Training data: the synthetic speech + emotion process (tools/train/expression_data.hpp), neutral
// and target sequences drawn independently; and/or moodcam-track CSV files labelled by domain
// (--data happy=clip.csv), so a maker can train on recordings of their own.
#include "core/nn/mlp.hpp"
#include "core/nn/model_file.hpp"
#include "core/transform/expression_mapper.hpp"
#include "tools/train/cyclegan.hpp"
#include "tools/train/expression_data.hpp"
#include "tools/train/int8_rounding.hpp"
#include "tools/train/line_plot.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

using namespace moodcam;
using train::ExpressionVector;

namespace {

struct Args {
	std::vector<Expression> targets = { Expression::Happy, Expression::Sad, Expression::Angry, Expression::Surprised };
	std::string out = "expression_maps.mcm";
	std::string plots; // folder for loss_<target>.png
	train::CycleGanSettings gan;
	train::SynthSettings synth;
	int sequences = 40; // per domain
	int frames = 300; // per sequence (10 s at 30 fps)
	bool synthetic = true;
	bool mirror = true; // add every sequence mirrored left ↔ right
	std::vector<std::string> merge; // bundles to join into --out instead of training
	std::multimap<Expression, std::string> csv;
};

[[noreturn]] void die(const std::string &message, int code = 1)
{
	std::fprintf(stderr, "moodcam-train: error: %s\n", message.c_str());
	std::exit(code);
}

int usage(FILE *to)
{
	std::fprintf(to, "usage: moodcam-train [--targets happy,sad,...] [--out expression_maps.mcm] [--plots DIR] [--steps N]\n"
			 "                     [--seed N] [--batch N] [--sequences N] [--frames N] [--data DOMAIN=track.csv ...]\n"
			 "                     [--no-synthetic] [--no-mirror] [--keep-weight W] [--identity-weight W] [--logit-skip]\n"
			 "                     [--neutral-expression-max A] [--neutral-asymmetry A] [--asymmetry A] [--learning-rate R]\n"
			 "Trains a CycleGAN (G: neutral -> target, F back, D_X, D_Y) per target on the synthetic speech +\n"
			 "emotion process and/or moodcam-track CSV files labelled by domain, and writes them as int8 networks.\n");
	return to == stdout ? 0 : 2;
}

Expression parseDomain(const std::string &name)
{
	Expression e;
	if (!parseExpression(name.c_str(), e))
		die("unknown expression '" + name + "' (one of " + expressionNameList() + ")", 2);
	return e;
}

long parseNumber(const std::string &what, const char *text, long lo, long hi)
{
	char *end = nullptr;
	const long v = std::strtol(text, &end, 10);
	if (!end || *end || end == text || v < lo || v > hi)
		die(what + " must be a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + text + "'", 2);
	return v;
}

double parseReal(const std::string &what, const char *text, double lo, double hi)
{
	char *end = nullptr;
	const double v = std::strtod(text, &end);
	if (!end || *end || end == text || !(v >= lo && v <= hi))
		die(what + " must be a number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + text + "'", 2);
	return v;
}

Args parseArgs(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		const auto value = [&]() -> const char * {
			if (i + 1 >= argc)
				die(k + " needs a value", 2);
			return argv[++i];
		};
		if (k == "--help" || k == "-h")
			std::exit(usage(stdout));
		else if (k == "--targets") {
			a.targets.clear();
			std::string list = value();
			for (std::size_t p = 0; p <= list.size();) {
				const std::size_t q = std::min(list.find(',', p), list.size());
				const Expression e = parseDomain(list.substr(p, q - p));
				if (e == Expression::Neutral)
					die("neutral is the source of every mapping, not a target", 2);
				a.targets.push_back(e);
				p = q + 1;
			}
		} else if (k == "--out")
			a.out = value();
		else if (k == "--plots")
			a.plots = value();
		else if (k == "--steps")
			a.gan.steps = static_cast<int>(parseNumber(k, value(), 1, 10000000));
		else if (k == "--seed")
			a.gan.seed = static_cast<std::uint64_t>(parseNumber(k, value(), 0, 1L << 40));
		else if (k == "--identity-weight")
			a.gan.identityWeight = static_cast<float>(parseReal(k, value(), 0.0, 100.0));
		else if (k == "--keep-weight")
			a.gan.keepWeight = static_cast<float>(parseReal(k, value(), 0.0, 100.0));
		else if (k == "--logit-skip")
			a.gan.logitSkip = true;
		else if (k == "--neutral-expression-max")
			a.synth.neutralExpressionMax = static_cast<float>(parseReal(k, value(), 0.0, 1.0));
		else if (k == "--neutral-asymmetry")
			a.synth.neutralAsymmetry = static_cast<float>(parseReal(k, value(), 0.0, 1.0));
		else if (k == "--instance-noise")
			a.gan.instanceNoise = static_cast<float>(parseReal(k, value(), 0.0, 1.0));
		else if (k == "--learning-rate")
			a.gan.learningRate = static_cast<float>(parseReal(k, value(), 1e-7, 1.0));
		else if (k == "--asymmetry")
			a.synth.maxAsymmetry = static_cast<float>(parseReal(k, value(), 0.0, 1.0));
		else if (k == "--symmetric-fraction")
			a.synth.symmetricFraction = static_cast<float>(parseReal(k, value(), 0.0, 1.0));
		else if (k == "--batch")
			a.gan.batch = static_cast<int>(parseNumber(k, value(), 1, 4096));
		else if (k == "--sequences")
			a.sequences = static_cast<int>(parseNumber(k, value(), 1, 100000));
		else if (k == "--frames")
			a.frames = static_cast<int>(parseNumber(k, value(), 2, 1000000));
		else if (k == "--merge")
			a.merge.push_back(value());
		else if (k == "--no-mirror")
			a.mirror = false;
		else if (k == "--no-synthetic")
			a.synthetic = false;
		else if (k == "--data") {
			const std::string spec = value();
			const std::size_t eq = spec.find('=');
			if (eq == std::string::npos)
				die("--data wants DOMAIN=FILE.csv, got '" + spec + "'", 2);
			a.csv.emplace(parseDomain(spec.substr(0, eq)), spec.substr(eq + 1));
		} else
			die("unknown option '" + k + "'", 2);
	}
	return a;
}

// The same expression on the other side of the face: _L ↔ _R, jawLeft ↔ jawRight, mouthLeft ↔ mouthRight.
ExpressionVector mirrored(const ExpressionVector &v)
{
	static const std::array<int, fit::kNumExpressions> partner = [] {
		const auto &names = train::ictShapeNames();
		std::array<int, fit::kNumExpressions> p {};
		for (int j = 0; j < fit::kNumExpressions; ++j) {
			std::string other = names[j];
			const auto swap = [&](const std::string &a, const std::string &b) {
				const std::size_t at = other.find(a);
				if (at != std::string::npos && at + a.size() == other.size())
					other.replace(at, a.size(), b);
				else if (const std::size_t bt = other.find(b); bt != std::string::npos && bt + b.size() == other.size())
					other.replace(bt, b.size(), a);
			};
			swap("_L", "_R");
			swap("Left", "Right");
			p[j] = j;
			for (int k = 0; k < fit::kNumExpressions; ++k)
				if (names[k] == other)
					p[j] = k;
		}
		return p;
	}();
	ExpressionVector out;
	for (int j = 0; j < fit::kNumExpressions; ++j)
		out(partner[j]) = v(j);
	return out;
}

// Neutral uses seeds [0, n), each target [n·(1 + target), n·(2 + target)): independent draws.
Eigen::MatrixXf domainSamples(const Args &a, const train::ExpressionSynth &synth, Expression domain)
{
	std::vector<train::ExpressionSequence> seqs;
	if (a.synthetic) {
		const std::uint64_t first =
			static_cast<std::uint64_t>(a.sequences) * (domain == Expression::Neutral ? 0 : 1 + static_cast<int>(domain));
		for (int s = 0; s < a.sequences; ++s)
			seqs.push_back(synth.generate(domain, a.frames, first + s));
	}
	auto range = a.csv.equal_range(domain);
	for (auto it = range.first; it != range.second; ++it) {
		auto read = train::readTrackCsv(it->second, domain);
		if (!read)
			die(read.status().message());
		seqs.insert(seqs.end(), read->begin(), read->end());
	}
	// A face mirrored is as likely as the face: with both in the data, no side is favoured by
	// chance (40 random sequences lean one way), and the maps learn no side of their own.
	if (a.mirror) {
		const std::size_t n = seqs.size();
		for (std::size_t i = 0; i < n; ++i) {
			train::ExpressionSequence m = seqs[i];
			for (ExpressionVector &v : m.frames)
				v = mirrored(v);
			seqs.push_back(std::move(m));
		}
	}
	Eigen::MatrixXf x = train::stackFrames(seqs);
	if (x.cols() < 2)
		die(std::string("no training data for ") + expressionName(domain) + " (no synthetic data and no --data file)");
	return x;
}

nn::MlpF32 toMlp(const train::TrainableMlp &trained, const std::string &what)
{
	const train::TrainableMlp t = trained.folded(); // any input normalisation folded into layer 0
	std::vector<nn::MlpLayerF32> layers;
	for (int l = 0; l < t.layers(); ++l) {
		const Eigen::MatrixXf &w = t.weights()[l];
		nn::MlpLayerF32 layer;
		layer.inputs = static_cast<int>(w.cols());
		layer.outputs = static_cast<int>(w.rows());
		layer.weight.resize(w.size());
		for (int r = 0; r < layer.outputs; ++r)
			for (int c = 0; c < layer.inputs; ++c)
				layer.weight[static_cast<std::size_t>(r) * layer.inputs + c] = w(r, c);
		layer.bias.assign(t.biases()[l].data(), t.biases()[l].data() + layer.outputs);
		layers.push_back(std::move(layer));
	}
	auto net = nn::MlpF32::create(std::move(layers), what, t.logitSkip());
	if (!net)
		die(net.status().message());
	return std::move(*net);
}

struct Int8Error {
	float mean = 0.0f, max = 0.0f;
};

Int8Error int8Error(const nn::MlpF32 &net, const nn::ModelFile &file, const std::string &prefix, const Eigen::MatrixXf &x)
{
	auto parsed = nn::ModelFile::parse(file.serialize(), "in-memory bundle");
	auto s8 = parsed ? nn::MlpS8::load(*parsed, prefix, net.inputs(), net.outputs(), nn::referenceKernels())
			 : Result<nn::MlpS8>(parsed.status());
	if (!s8)
		die(s8.status().message());
	Int8Error e;
	std::vector<float> f(net.outputs()), q(net.outputs());
	double sum = 0.0;
	for (Eigen::Index c = 0; c < x.cols(); ++c) {
		const Eigen::VectorXf col = x.col(c);
		net.run(col.data(), f.data());
		s8->run(col.data(), q.data());
		for (int i = 0; i < net.outputs(); ++i) {
			const float d = std::fabs(f[i] - q[i]);
			sum += d;
			e.max = std::max(e.max, d);
		}
	}
	e.mean = static_cast<float>(sum / (static_cast<double>(x.cols()) * net.outputs()));
	return e;
}

void plotLosses(const std::vector<train::LossPoint> &history, Expression target, const std::string &path)
{
	std::vector<float> x;
	train::PlotSeries g { "G adversarial", {}, { 200, 80, 30 } }, f { "F adversarial", {}, { 30, 140, 30 } },
		cyc { "cycle (Eq. 3)", {}, { 30, 30, 200 } }, dx { "D_X", {}, { 160, 160, 40 } }, dy { "D_Y", {}, { 160, 40, 160 } };
	for (const train::LossPoint &p : history) {
		x.push_back(static_cast<float>(p.step));
		g.y.push_back(p.adversarialG);
		f.y.push_back(p.adversarialF);
		cyc.y.push_back(p.cycle);
		dx.y.push_back(p.discriminatorX);
		dy.y.push_back(p.discriminatorY);
	}
	train::PlotSettings ps;
	ps.title = std::string("CycleGAN neutral <-> ") + expressionName(target) + ": losses";
	ps.xLabel = "training step";
	ps.logY = true;
	if (Status s = train::writePng(path, train::linePlot(x, { g, f, cyc, dx, dy }, ps)); !s)
		die(s.message());
}

Status addFloor(nn::ModelFile &bundle, Expression target)
{
	const train::ExpressionVector floor = train::visibleTargetFloor(target);
	return bundle.add(transform::pairTensorName(target, "floor"), nn::DType::F32, { fit::kNumExpressions },
			  std::span<const float>(floor.data(), floor.size()));
}

} // namespace

int main(int argc, char **argv)
{
	const Args a = parseArgs(argc, argv);
	if (!a.merge.empty()) {
		// Targets trained apart (in parallel) joined into one bundle; a target twice is an error.
		nn::ModelFile joined;
		for (const std::string &path : a.merge) {
			auto part = nn::ModelFile::readFile(path);
			if (!part)
				die(part.status().message());
			for (const nn::Tensor &t : part->tensors())
				if (!t.name.ends_with(".floor"))
					if (Status s = joined.add(t.name, t.dtype, t.shape, std::span<const std::byte>(t.data)); !s)
						die("'" + path + "': " + s.message());
		}
		// The floors are the table's (expression_data.cpp), not the parts': a bundle merged on its
		// own takes the table's current floors without training again.
		for (int e = 1; e < kNumTargetExpressions; ++e) {
			const auto target = static_cast<Expression>(e);
			if (joined.find(transform::pairTensorName(target, "g.l0.weight")))
				if (Status s = addFloor(joined, target); !s)
					die(s.message());
		}
		if (Status s = joined.writeFile(a.out); !s)
			die(s.message());
		std::printf("wrote %s (%zu tensors from %zu files)\n", a.out.c_str(), joined.tensors().size(), a.merge.size());
		return 0;
	}
	auto synth = train::ExpressionSynth::create(train::ictShapeNames(), a.synth);
	if (!synth)
		die(synth.status().message());
	if (!a.plots.empty())
		std::filesystem::create_directories(a.plots);

	nn::ModelFile bundle;
	const Eigen::MatrixXf x = domainSamples(a, *synth, Expression::Neutral);
	for (Expression target : a.targets) {
		const Eigen::MatrixXf y = domainSamples(a, *synth, target);
		const char *name = expressionName(target);
		std::printf("%s: %ld neutral and %ld %s samples%s, %d steps of %d (seed %llu)\n", name, static_cast<long>(x.cols()),
			    static_cast<long>(y.cols()), name, a.mirror ? " (mirrored copies included)" : "", a.gan.steps, a.gan.batch,
			    static_cast<unsigned long long>(a.gan.seed));
		std::fflush(stdout);
		const auto start = std::chrono::steady_clock::now();
		train::CycleGan gan;
		gan.train(x, y, a.gan, [&](const train::LossPoint &p) {
			if (p.step % std::max(1, a.gan.steps / 10) == 0)
				std::printf("  step %6d  G %.3f  F %.3f  cycle %.4f  D_X %.3f  D_Y %.3f\n", p.step, p.adversarialG,
					    p.adversarialF, p.cycle, p.discriminatorX, p.discriminatorY);
			std::fflush(stdout);
		});
		const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

		const std::string prefix = name;
		const nn::MlpF32 g = toMlp(gan.g(), prefix + " G"), f = toMlp(gan.f(), prefix + " F"),
				 dx = toMlp(gan.dX(), prefix + " D_X"), dy = toMlp(gan.dY(), prefix + " D_Y");
		const Eigen::MatrixXf gx = gan.g().predict(x), fy = gan.f().predict(y);
		// Each network is rounded to int8 on the inputs it meets (int8_rounding.hpp), then stored.
		Eigen::MatrixXf xfy(x.rows(), x.cols() + fy.cols()), ygx(y.rows(), y.cols() + gx.cols());
		xfy << x, fy;
		ygx << y, gx;
		const nn::MlpF32 gr = train::roundForInt8(g, x), fr = train::roundForInt8(f, y), dxr = train::roundForInt8(dx, xfy),
				 dyr = train::roundForInt8(dy, ygx);
		Status s = nn::addQuantizedMlp(bundle, prefix + ".g", gr, train::inputRanges(gr, x));
		if (s)
			s = nn::addQuantizedMlp(bundle, prefix + ".f", fr, train::inputRanges(fr, y));
		if (s)
			s = nn::addQuantizedMlp(bundle, prefix + ".dx", dxr, train::inputRanges(dxr, xfy));
		if (s)
			s = nn::addQuantizedMlp(bundle, prefix + ".dy", dyr, train::inputRanges(dyr, ygx));
		const Eigen::VectorXf meanX = x.rowwise().mean(), meanY = y.rowwise().mean();
		if (s)
			s = bundle.add(prefix + ".mean_x", nn::DType::F32, { fit::kNumExpressions },
				       std::span<const float>(meanX.data(), meanX.size()));
		if (s)
			s = bundle.add(prefix + ".mean_y", nn::DType::F32, { fit::kNumExpressions },
				       std::span<const float>(meanY.data(), meanY.size()));
		if (s)
			s = addFloor(bundle, target);
		if (!s)
			die(s.message());
		const Int8Error eg = int8Error(g, bundle, prefix + ".g", x), ef = int8Error(f, bundle, prefix + ".f", y);
		std::printf("%s: trained in %.1f s; int8 vs float: G mean %.5f max %.4f, F mean %.5f max %.4f\n", name, seconds, eg.mean,
			    eg.max, ef.mean, ef.max);
		// The box runs the int8 form; what it loses against the trained float form is reported.
		if (eg.max > 0.01f || ef.max > 0.01f)
			std::printf("%s: warning: the int8 networks differ from the float ones by more than 0.01 at worst\n", name);
		if (!a.plots.empty())
			plotLosses(gan.history(), target, a.plots + "/loss_" + prefix + ".png");
	}
	if (Status s = bundle.writeFile(a.out); !s)
		die(s.message());
	std::printf("wrote %s\n", a.out.c_str());
	return 0;
}
