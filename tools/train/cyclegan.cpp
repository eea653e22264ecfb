// CycleGAN trainer for the expression mapping (paper §4): MLP forward/backward, Adam, and the Eq. 3–5 training loop.
#include "tools/train/cyclegan.hpp"

#include "core/nn/mlp.hpp"

#include <cassert>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace moodcam::train {

namespace {

// A uniform double in [0, 1) from the top 53 bits of one raw draw.
double uniform01(std::mt19937_64 &rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// log(1 + e^z) without overflow for large z or loss of precision for very negative z.
float softplus(float z) { return std::max(z, 0.0f) + std::log1p(std::exp(-std::abs(z))); }

float sigmoid(float z) { return 1.0f / (1.0f + std::exp(-z)); }

// A minibatch: batch columns of data drawn uniformly with replacement. The modulo's bias is
// count / 2^64, nothing for any data set that fits in memory.
Eigen::MatrixXf drawBatch(const Eigen::MatrixXf &data, int batch, std::mt19937_64 &rng)
{
	Eigen::MatrixXf out(data.rows(), batch);
	const auto count = static_cast<std::uint64_t>(data.cols());
	for (int j = 0; j < batch; ++j)
		out.col(j) = data.col(static_cast<Eigen::Index>(rng() % count));
	return out;
}

// x plus N(0, std²) noise per entry (instance noise); x itself when std is 0.
Eigen::MatrixXf withNoise(const Eigen::MatrixXf &x, float std, std::mt19937_64 &rng)
{
	if (std <= 0.0f)
		return x;
	Eigen::MatrixXf out = x;
	for (Eigen::Index i = 0; i < out.size(); ++i)
		out.data()[i] += static_cast<float>(std * standardNormal(rng));
	return out;
}

std::vector<int> networkSizes(int in, int hidden, int hiddenLayers, int out)
{
	std::vector<int> sizes { in };
	sizes.insert(sizes.end(), hiddenLayers, hidden);
	sizes.push_back(out);
	return sizes;
}

// One discriminator's BCE (the negated Eq. 4, as a loss to minimise), mean over each batch, on the
// logits zReal (1 × B) of real samples and zFake (1 × B) of generated ones:
//   L_D = mean softplus(−zReal) + mean softplus(zFake)   since −log σ(z) = softplus(−z), −log(1 − σ(z)) = softplus(z)
//   dL/dzReal = (σ(zReal) − 1) / B,   dL/dzFake = σ(zFake) / B
float discriminatorLoss(const Eigen::MatrixXf &zReal, const Eigen::MatrixXf &zFake, Eigen::MatrixXf &dReal, Eigen::MatrixXf &dFake)
{
	const float invReal = 1.0f / static_cast<float>(zReal.cols());
	const float invFake = 1.0f / static_cast<float>(zFake.cols());
	dReal = zReal.unaryExpr([invReal](float z) { return (sigmoid(z) - 1.0f) * invReal; });
	dFake = zFake.unaryExpr([invFake](float z) { return sigmoid(z) * invFake; });
	const float lossReal = zReal.unaryExpr([](float z) { return softplus(-z); }).sum() * invReal;
	const float lossFake = zFake.unaryExpr([](float z) { return softplus(z); }).sum() * invFake;
	return lossReal + lossFake;
}

// The generator's non-saturating adversarial loss on the discriminator's logits z (1 × B) of its
// samples: maximise log D(G(x)) instead of minimising log(1 − D(G(x))) of Eq. 4, which has the same
// fixed point but does not vanish while D still wins easily (Goodfellow et al. 2014).
//   L = mean softplus(−z),   dL/dz = (σ(z) − 1) / B
float generatorLoss(const Eigen::MatrixXf &z, Eigen::MatrixXf &dz)
{
	const float inv = 1.0f / static_cast<float>(z.cols());
	dz = z.unaryExpr([inv](float v) { return (sigmoid(v) - 1.0f) * inv; });
	return z.unaryExpr([](float v) { return softplus(-v); }).sum() * inv;
}

// One direction of Eq. 3, ‖reconstruction − original‖₁ as a mean over dims and batch (d × B), and
// its gradient scale · sign(r) / (d B) (0 where r = 0, the subgradient that keeps the exact fit).
float cycleLoss(const Eigen::MatrixXf &reconstruction, const Eigen::MatrixXf &original, float scale, Eigen::MatrixXf &dReconstruction)
{
	const Eigen::MatrixXf r = reconstruction - original;
	const float inv = 1.0f / static_cast<float>(r.size());
	dReconstruction = r.unaryExpr([s = scale * inv](float v) { return v > 0.0f ? s : (v < 0.0f ? -s : 0.0f); });
	return r.cwiseAbs().sum() * inv;
}

template <typename M> void adamUpdate(M &param, M &grad, M &m, M &v, float learningRate, float correction1, float correction2)
{
	using T = TrainableMlp;
	m = T::kBeta1 * m + (1.0f - T::kBeta1) * grad;
	v = T::kBeta2 * v + (1.0f - T::kBeta2) * grad.cwiseAbs2();
	// θ ← θ − lr · m̂ / (√v̂ + ε), m̂ = m / (1 − β1^t), v̂ = v / (1 − β2^t)
	param.array() -= learningRate * (m.array() / correction1) / ((v.array() / correction2).sqrt() + T::kEpsilon);
	grad.setZero();
}

std::string shape(const Eigen::MatrixXf &m) { return std::to_string(m.rows()) + " × " + std::to_string(m.cols()); }

void checkInputs(const Eigen::MatrixXf &x, const Eigen::MatrixXf &y, const CycleGanSettings &s)
{
	auto fail = [](const std::string &what) { throw std::invalid_argument("CycleGan::train: " + what); };
	if (x.size() == 0 || y.size() == 0)
		fail("empty training data (x is " + shape(x) + ", y is " + shape(y) + ")");
	if (x.rows() != y.rows())
		fail("x and y have different dimensions (x is " + shape(x) + ", y is " + shape(y) + ")");
	if (!x.allFinite() || !y.allFinite())
		fail("training data holds NaN or infinite values");
	if (s.hidden < 1 || s.hiddenLayers < 1)
		fail("hidden = " + std::to_string(s.hidden) + " and hiddenLayers = " + std::to_string(s.hiddenLayers) +
		     " must both be at least 1");
	if (s.batch < 1 || s.steps < 0)
		fail("batch = " + std::to_string(s.batch) + " must be at least 1 and steps = " + std::to_string(s.steps) + " not negative");
	if (!(s.learningRate > 0.0f) || !std::isfinite(s.learningRate) || !(s.lambda >= 0.0f) || !std::isfinite(s.lambda))
		fail("learningRate = " + std::to_string(s.learningRate) + " must be positive and lambda = " + std::to_string(s.lambda) +
		     " not negative");
	if (!(s.instanceNoise >= 0.0f) || !(s.identityWeight >= 0.0f) || !(s.keepWeight >= 0.0f))
		fail("instanceNoise = " + std::to_string(s.instanceNoise) + " and identityWeight = " + std::to_string(s.identityWeight) +
		     " must not be negative");
}

} // namespace

double standardNormal(std::mt19937_64 &rng)
{
	// z = √(−2 ln u1) cos(2π u2), u1 ∈ (0, 1] so the log is finite, u2 ∈ [0, 1). The sine half is
	// dropped: one draw per call keeps the stream position independent of call history.
	const double u1 = 1.0 - uniform01(rng);
	const double u2 = uniform01(rng);
	return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

TrainableMlp::TrainableMlp(std::vector<int> sizes, std::mt19937_64 &rng, float initStd)
{
	assert(sizes.size() >= 2);
	for (size_t l = 0; l + 1 < sizes.size(); ++l) {
		const int in = sizes[l], out = sizes[l + 1];
		assert(in > 0 && out > 0);
		Eigen::MatrixXf w(out, in);
		// Row by row, so the draw order is fixed whatever Eigen's storage order.
		for (int r = 0; r < out; ++r)
			for (int c = 0; c < in; ++c)
				w(r, c) = static_cast<float>(initStd * standardNormal(rng));
		w_.push_back(std::move(w));
		b_.push_back(Eigen::VectorXf::Zero(out));
		gw_.push_back(Eigen::MatrixXf::Zero(out, in));
		gb_.push_back(Eigen::VectorXf::Zero(out));
	}
	mw_ = gw_;
	vw_ = gw_;
	mb_ = gb_;
	vb_ = gb_;
}

void TrainableMlp::setInputNormalisation(const Eigen::VectorXf &offset, const Eigen::VectorXf &scale)
{
	assert(!w_.empty() && offset.size() == w_[0].cols() && scale.size() == w_[0].cols());
	inputOffset_ = offset;
	inputScale_ = scale;
}

void TrainableMlp::setLogitSkip(bool on)
{
	assert(!on || (!w_.empty() && w_.front().cols() == w_.back().rows()));
	logitSkip_ = on;
}

TrainableMlp TrainableMlp::folded() const
{
	TrainableMlp plain = *this;
	if (inputScale_.size() == 0)
		return plain;
	// w0 ((x − o) ⊙ s) + b0 = (w0 diag(s)) x + (b0 − w0 diag(s) o)
	plain.w_[0] = w_[0] * inputScale_.asDiagonal();
	plain.b_[0] = b_[0] - plain.w_[0] * inputOffset_;
	plain.inputOffset_.resize(0);
	plain.inputScale_.resize(0);
	return plain;
}

Eigen::MatrixXf TrainableMlp::normalised(const Eigen::MatrixXf &x) const
{
	if (inputScale_.size() == 0)
		return x;
	return ((x.colwise() - inputOffset_).array().colwise() * inputScale_.array()).matrix();
}

std::vector<int> TrainableMlp::sizes() const
{
	std::vector<int> sizes;
	if (w_.empty())
		return sizes;
	sizes.push_back(static_cast<int>(w_[0].cols()));
	for (const Eigen::MatrixXf &w : w_)
		sizes.push_back(static_cast<int>(w.rows()));
	return sizes;
}

TrainableMlp::Trace TrainableMlp::forward(const Eigen::MatrixXf &x) const
{
	assert(!w_.empty() && x.rows() == w_[0].cols());
	Trace t;
	t.inputs.reserve(w_.size());
	t.inputs.push_back(normalised(x));
	const size_t last = w_.size() - 1;
	for (size_t l = 0; l < last; ++l) {
		Eigen::MatrixXf z = w_[l] * t.inputs.back();
		z.colwise() += b_[l];
		t.inputs.push_back(z.cwiseMax(0.0f)); // ReLU
	}
	t.logits.noalias() = w_[last] * t.inputs.back();
	t.logits.colwise() += b_[last];
	if (logitSkip_) {
		t.logits += x.unaryExpr([](float v) { return nn::skipLogit(v); });
		t.skipSlope = x.unaryExpr(
			[](float v) { return v > nn::kSkipFloor && v < 1.0f - nn::kSkipFloor ? 1.0f / (v * (1.0f - v)) : 0.0f; });
	}
	t.output = t.logits.unaryExpr([](float z) { return sigmoid(z); });
	return t;
}

Eigen::MatrixXf TrainableMlp::predict(const Eigen::MatrixXf &x) const
{
	assert(!w_.empty() && x.rows() == w_[0].cols());
	Eigen::MatrixXf a = normalised(x);
	const size_t last = w_.size() - 1;
	for (size_t l = 0; l < last; ++l) {
		Eigen::MatrixXf z = w_[l] * a;
		z.colwise() += b_[l];
		a = z.cwiseMax(0.0f);
	}
	Eigen::MatrixXf z = w_[last] * a;
	z.colwise() += b_[last];
	if (logitSkip_)
		z += x.unaryExpr([](float v) { return nn::skipLogit(v); });
	return z.unaryExpr([](float v) { return sigmoid(v); });
}

Eigen::MatrixXf TrainableMlp::backwardLogits(const Trace &trace, const Eigen::MatrixXf &dLogits, Gradients mode)
{
	assert(trace.inputs.size() == w_.size() && dLogits.rows() == trace.logits.rows() && dLogits.cols() == trace.logits.cols());
	// dz: dL/dz of layer l (sizes[l+1] × B). Going down: dL/dw[l] = dz a[l]ᵀ, dL/db[l] = Σ_batch dz,
	// dL/da[l] = w[l]ᵀ dz, and below a ReLU dz[l−1] = dL/da[l] ⊙ [a[l] > 0].
	Eigen::MatrixXf dz = dLogits;
	for (size_t l = w_.size(); l-- > 0;) {
		const Eigen::MatrixXf &a = trace.inputs[l];
		if (mode == Gradients::Accumulate) {
			gw_[l].noalias() += dz * a.transpose();
			gb_[l] += dz.rowwise().sum();
		}
		Eigen::MatrixXf da = w_[l].transpose() * dz;
		if (l == 0) {
			Eigen::MatrixXf dx = inputScale_.size() ? Eigen::MatrixXf(da.array().colwise() * inputScale_.array()) : da;
			if (logitSkip_)
				dx += dLogits.cwiseProduct(trace.skipSlope);
			return dx;
		}
		dz = (a.array() > 0.0f).select(da, 0.0f);
	}
	return {}; // not reached: there is at least one layer
}

Eigen::MatrixXf TrainableMlp::backward(const Trace &trace, const Eigen::MatrixXf &dOutput, Gradients mode)
{
	// dL/dz = dL/dσ · σ (1 − σ)
	const Eigen::MatrixXf dLogits = dOutput.array() * trace.output.array() * (1.0f - trace.output.array());
	return backwardLogits(trace, dLogits, mode);
}

void TrainableMlp::zeroGradients()
{
	for (Eigen::MatrixXf &g : gw_)
		g.setZero();
	for (Eigen::VectorXf &g : gb_)
		g.setZero();
}

void TrainableMlp::adamStep(float learningRate)
{
	++adamSteps_;
	const auto t = static_cast<double>(adamSteps_);
	const auto correction1 = static_cast<float>(1.0 - std::pow(static_cast<double>(kBeta1), t));
	const auto correction2 = static_cast<float>(1.0 - std::pow(static_cast<double>(kBeta2), t));
	for (size_t l = 0; l < w_.size(); ++l) {
		adamUpdate(w_[l], gw_[l], mw_[l], vw_[l], learningRate, correction1, correction2);
		adamUpdate(b_[l], gb_[l], mb_[l], vb_[l], learningRate, correction1, correction2);
	}
}

struct CycleGan::StepLosses {
	double adversarialG = 0, adversarialF = 0, cycle = 0, discriminatorX = 0, discriminatorY = 0, identity = 0;
};

CycleGan::StepLosses CycleGan::step(const Eigen::MatrixXf &xBatch, const Eigen::MatrixXf &yBatch, const CycleGanSettings &s,
				    std::mt19937_64 &rng)
{
	using G = TrainableMlp::Gradients;
	StepLosses losses;

	// The generated samples serve both steps: G and F do not change during the discriminator step,
	// so their traces are still exact for the generator step.
	const TrainableMlp::Trace gx = g_.forward(xBatch); // G(x), dims × B
	const TrainableMlp::Trace fy = f_.forward(yBatch); // F(y)

	// Discriminator step: minimise −Egan (Eq. 4) over D_Y and D_X.
	{
		Eigen::MatrixXf dReal, dFake;
		const TrainableMlp::Trace real = dY_.forward(withNoise(yBatch, s.instanceNoise, rng));
		const TrainableMlp::Trace fake = dY_.forward(withNoise(gx.output, s.instanceNoise, rng));
		losses.discriminatorY = discriminatorLoss(real.logits, fake.logits, dReal, dFake);
		dY_.backwardLogits(real, dReal);
		dY_.backwardLogits(fake, dFake);
		dY_.adamStep(s.learningRate);
	}
	{
		Eigen::MatrixXf dReal, dFake;
		const TrainableMlp::Trace real = dX_.forward(withNoise(xBatch, s.instanceNoise, rng));
		const TrainableMlp::Trace fake = dX_.forward(withNoise(fy.output, s.instanceNoise, rng));
		losses.discriminatorX = discriminatorLoss(real.logits, fake.logits, dReal, dFake);
		dX_.backwardLogits(real, dReal);
		dX_.backwardLogits(fake, dFake);
		dX_.adamStep(s.learningRate);
	}

	// Generator step on Eq. 5 against the updated discriminators: adversarial terms (non-saturating)
	// plus λ times the cycle loss (Eq. 3), G and F together.
	Eigen::MatrixXf dGx, dFy; // dL/dG(x), dL/dF(y), dims × B
	{
		Eigen::MatrixXf dz;
		const TrainableMlp::Trace judged = dY_.forward(withNoise(gx.output, s.instanceNoise, rng));
		losses.adversarialG = generatorLoss(judged.logits, dz);
		dGx = dY_.backwardLogits(judged, dz, G::Skip);
	}
	{
		Eigen::MatrixXf dz;
		const TrainableMlp::Trace judged = dX_.forward(withNoise(fy.output, s.instanceNoise, rng));
		losses.adversarialF = generatorLoss(judged.logits, dz);
		dFy = dX_.backwardLogits(judged, dz, G::Skip);
	}
	{
		// x → G(x) → F(G(x)): F's gradients accumulate here, and the path continues into G.
		Eigen::MatrixXf dReconstruction;
		const TrainableMlp::Trace fgx = f_.forward(gx.output);
		losses.cycle += cycleLoss(fgx.output, xBatch, s.lambda, dReconstruction);
		dGx += f_.backward(fgx, dReconstruction);
	}
	{
		// y → F(y) → G(F(y)): a second application of G, with its own trace.
		Eigen::MatrixXf dReconstruction;
		const TrainableMlp::Trace gfy = g_.forward(fy.output);
		losses.cycle += cycleLoss(gfy.output, yBatch, s.lambda, dReconstruction);
		dFy += g_.backward(gfy, dReconstruction);
	}
	if (s.identityWeight > 0.0f) {
		// Identity term (not in the paper): ‖G(y) − y‖₁ + ‖F(x) − x‖₁, same mean as Eq. 3, weight
		// identityWeight · λ. Eq. 3–5 accept any measure-preserving rearrangement of the domains
		// (a mouth that closes when the source opens); this prefers the map that changes least.
		Eigen::MatrixXf dIdentity;
		const TrainableMlp::Trace gy = g_.forward(yBatch);
		losses.identity += cycleLoss(gy.output, yBatch, s.identityWeight * s.lambda, dIdentity);
		g_.backward(gy, dIdentity);
		const TrainableMlp::Trace fx = f_.forward(xBatch);
		losses.identity += cycleLoss(fx.output, xBatch, s.identityWeight * s.lambda, dIdentity);
		f_.backward(fx, dIdentity);
	}
	if (s.keepWeight > 0.0f) {
		// Keeping term (not in the paper): ‖G(x) − x‖₁ + ‖F(y) − y‖₁, weight keepWeight · λ. Eq. 3–5
		// accept any rearrangement of the domains (a mouth that closes when the source opens); an
		// L1 price on change makes the map alter what the target needs and leave the rest.
		Eigen::MatrixXf dKeep;
		losses.identity += cycleLoss(gx.output, xBatch, s.keepWeight * s.lambda, dKeep);
		dGx += dKeep;
		losses.identity += cycleLoss(fy.output, yBatch, s.keepWeight * s.lambda, dKeep);
		dFy += dKeep;
	}
	g_.backward(gx, dGx);
	f_.backward(fy, dFy);
	g_.adamStep(s.learningRate);
	f_.adamStep(s.learningRate);
	return losses;
}

void CycleGan::train(const Eigen::MatrixXf &x, const Eigen::MatrixXf &y, const CycleGanSettings &s,
		     const std::function<void(const LossPoint &)> &onLog)
{
	checkInputs(x, y, s);
	const int dims = static_cast<int>(x.rows());
	std::mt19937_64 rng(s.seed);
	g_ = TrainableMlp(networkSizes(dims, s.hidden, s.hiddenLayers, dims), rng);
	f_ = TrainableMlp(networkSizes(dims, s.hidden, s.hiddenLayers, dims), rng);
	dX_ = TrainableMlp(networkSizes(dims, s.hidden, s.hiddenLayers, 1), rng);
	dY_ = TrainableMlp(networkSizes(dims, s.hidden, s.hiddenLayers, 1), rng);
	g_.setLogitSkip(s.logitSkip);
	f_.setLogitSkip(s.logitSkip);
	history_.clear();
	if (s.normaliseInputs) {
		const auto stats = [](const Eigen::MatrixXf &v, Eigen::VectorXf &mean, Eigen::VectorXf &invStd) {
			mean = v.rowwise().mean();
			const Eigen::VectorXf var = (v.colwise() - mean).array().square().rowwise().mean();
			invStd = var.array().sqrt().max(0.05f).inverse();
		};
		Eigen::VectorXf mx, sx, my, sy;
		stats(x, mx, sx);
		stats(y, my, sy);
		g_.setInputNormalisation(mx, sx);
		dX_.setInputNormalisation(mx, sx);
		f_.setInputNormalisation(my, sy);
		dY_.setInputNormalisation(my, sy);
	}

	StepLosses sum;
	int since = 0;
	for (int i = 1; i <= s.steps; ++i) {
		const Eigen::MatrixXf xBatch = drawBatch(x, s.batch, rng);
		const Eigen::MatrixXf yBatch = drawBatch(y, s.batch, rng);
		const StepLosses l = step(xBatch, yBatch, s, rng);
		sum.adversarialG += l.adversarialG;
		sum.adversarialF += l.adversarialF;
		sum.cycle += l.cycle;
		sum.identity += l.identity;
		sum.discriminatorX += l.discriminatorX;
		sum.discriminatorY += l.discriminatorY;
		++since;
		if (s.logEvery <= 0 || (i % s.logEvery != 0 && i != s.steps))
			continue;
		const double inv = 1.0 / since;
		const LossPoint point { i,
					static_cast<float>(sum.adversarialG * inv),
					static_cast<float>(sum.adversarialF * inv),
					static_cast<float>(sum.cycle * inv),
					static_cast<float>(sum.identity * inv),
					static_cast<float>(sum.discriminatorX * inv),
					static_cast<float>(sum.discriminatorY * inv) };
		history_.push_back(point);
		if (onLog)
			onLog(point);
		sum = {};
		since = 0;
	}
}

} // namespace moodcam::train
