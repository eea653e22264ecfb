// CycleGAN trainer for the expression mapping (paper §4): generators and discriminators as MLPs on blendshape vectors.
//
// Host-only and offline: dynamic Eigen matrices, one thread, no care for allocations. Samples are
// columns (dims × count), so one matrix product runs a whole minibatch through a layer. Training is
// deterministic for a seed: the weights come out bit-identical for the same inputs and settings on
// one machine (Eigen single-threaded, no std distributions).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <random>
#include <vector>

namespace moodcam::train {

// One draw of N(0, 1) by Box–Muller from two raw 64-bit outputs of rng. The standard library's
// normal_distribution differs between implementations; this does not.
double standardNormal(std::mt19937_64 &rng);

// A fully connected network sizes[0] → sizes[1] → … → sizes.back(): ReLU on the hidden layers,
// a sigmoid on the output (paper §4.2). Layer l maps a (sizes[l] × batch) to
// z = w[l] a + b[l] (sizes[l+1] × batch), w[l] is sizes[l+1] × sizes[l], b[l] has sizes[l+1] rows.
class TrainableMlp
{
public:
	// What one application of the network keeps for its backward pass. The same network is applied
	// several times per training step (G on x and G on F(y)), so each application has its own trace.
	struct Trace {
		std::vector<Eigen::MatrixXf> inputs; // inputs[l]: what layer l saw (sizes[l] × batch); [0] is x
		Eigen::MatrixXf logits; // sizes.back() × batch, before the sigmoid
		Eigen::MatrixXf output; // sigmoid(logits)
		Eigen::MatrixXf skipSlope; // with a logit skip: d logit(x̂)/dx (0 where the floor clamps)
	};
	// Whether a backward pass adds into the parameter gradients or only returns dL/dInput (a generator
	// step backpropagates through a discriminator that it must not train).
	enum class Gradients { Accumulate, Skip };

	static constexpr float kInitStd = 0.01f; // paper §4.2: weights ~ N(0, 0.01)
	// Adam as in the CycleGAN reference: a short momentum (β1 = 0.5) keeps the adversarial game from
	// overshooting; β2 and ε are Adam's usual ones.
	static constexpr float kBeta1 = 0.5f;
	static constexpr float kBeta2 = 0.999f;
	static constexpr float kEpsilon = 1e-8f;

	TrainableMlp() = default;
	// Weights ~ N(0, initStd²) drawn row by row, layer by layer, from rng; biases 0. sizes has at
	// least two entries, all positive (a programmer's bug otherwise).
	TrainableMlp(std::vector<int> sizes, std::mt19937_64 &rng, float initStd = kInitStd);

	// A logit skip (nn::MlpF32's, mlp.hpp): logits += logit(x̂) of the raw input. Needs
	// sizes[0] == sizes.back(). Off by default.
	void setLogitSkip(bool on);
	bool logitSkip() const noexcept { return logitSkip_; }

	// x: sizes[0] × batch. The trace's output is sizes.back() × batch.
	Trace forward(const Eigen::MatrixXf &x) const;
	// forward() without keeping the activations.
	Eigen::MatrixXf predict(const Eigen::MatrixXf &x) const;

	// dLogits: dL/dz of the last layer (sizes.back() × batch), for losses written on the logits (the
	// log-sigmoid of a BCE) that would lose precision through the sigmoid. Returns dL/dx (sizes[0] × batch).
	Eigen::MatrixXf backwardLogits(const Trace &trace, const Eigen::MatrixXf &dLogits, Gradients mode = Gradients::Accumulate);
	// dOutput: dL/d(sigmoid output); chained through σ' = σ(1 − σ), then as backwardLogits().
	Eigen::MatrixXf backward(const Trace &trace, const Eigen::MatrixXf &dOutput, Gradients mode = Gradients::Accumulate);

	// An input normalisation x → (x − offset) ⊙ scale (sizes[0] each) before layer 0. It is part of
	// the parametrisation Adam sees, not of the function class: folded() gives the plain network.
	void setInputNormalisation(const Eigen::VectorXf &offset, const Eigen::VectorXf &scale);
	// The same function with the normalisation folded into layer 0 (w0 diag(scale), b0 − w0 diag(scale)
	// offset): what the int8 converter takes.
	TrainableMlp folded() const;
	void zeroGradients();
	// One Adam step on the accumulated gradients (bias-corrected moments), then zeroGradients().
	void adamStep(float learningRate);

	// Mutable access is for loading weights and for finite-difference checks; shapes must be kept.
	// With an input normalisation set, layer 0 acts on the normalised input: export folded().
	const std::vector<Eigen::MatrixXf> &weights() const noexcept { return w_; }
	const std::vector<Eigen::VectorXf> &biases() const noexcept { return b_; }
	std::vector<Eigen::MatrixXf> &weights() noexcept { return w_; }
	std::vector<Eigen::VectorXf> &biases() noexcept { return b_; }
	const std::vector<Eigen::MatrixXf> &weightGradients() const noexcept { return gw_; }
	const std::vector<Eigen::VectorXf> &biasGradients() const noexcept { return gb_; }
	std::vector<int> sizes() const;
	int layers() const noexcept { return static_cast<int>(w_.size()); }

private:
	std::vector<Eigen::MatrixXf> w_, gw_, mw_, vw_; // weights, their gradients, Adam's two moments
	std::vector<Eigen::VectorXf> b_, gb_, mb_, vb_;
	long adamSteps_ = 0;
	Eigen::VectorXf inputOffset_, inputScale_;
	bool logitSkip_ = false;
	Eigen::MatrixXf normalised(const Eigen::MatrixXf &x) const;
};

struct CycleGanSettings {
	// Paper §4.2: three hidden layers of 100 units in all four networks.
	int hidden = 100;
	int hiddenLayers = 3;
	// Eq. 5: weight of the cycle loss. With the L1 taken as a mean over dimensions (see LossPoint),
	// λ = 10 balances it against the adversarial terms whatever the vector length.
	float lambda = 10.0f;
	// Adam's step, the CycleGAN reference's. The N(0, 0.01) start is tiny (≈ 0.1 of Glorot's scale
	// for 100 units), but Adam moves every weight by ≈ lr per step whatever its gradient's size, so
	// the nets leave the flat start within a few hundred steps; 1e-3 learns the small toy faster but
	// lets the 53-d discriminators win.
	float learningRate = 2e-4f;
	// The paper trained with batch 1 for 200 epochs (8 h on a GPU); 64 gives a smoother adversarial
	// gradient and uses the matrix products well on one core.
	int batch = 64;
	// ≈ 130 passes over 10k samples at batch 64.
	int steps = 20000;
	// Each network sees its domain standardised per dimension ((v − mean) / max(std, 0.05)), folded
	// away by TrainableMlp::folded() for export. On raw [0, 1] inputs every row of a first layer gets
	// same-signed Adam updates (inputs ≥ 0, tiny N(0, 0.01) start), so a discriminator ends up seeing
	// little more than Σ v and a generator's outputs collapse onto one direction: the 4-d box test
	// needs this. Off by default: on 53-d blendshapes the rescaled near-constant shapes let the
	// discriminators win outright (D ≈ 0.93 on real, 0.13 on generated after 10 000 steps).
	bool normaliseInputs = false;
	// Std of Gaussian noise added to every discriminator input, real and generated (instance
	// noise, Sønderby et al. 2016): blurs the exact zeros of clamped shapes that a sigmoid output
	// can never produce. 0: off, as in the paper.
	float instanceNoise = 0.0f;
	// Weight, relative to λ, of an identity term ‖G(y) − y‖₁ + ‖F(x) − x‖₁ (Zhu et al.'s reference
	// code, not the paper). Eq. 3–5 leave the correspondence of dimensions open; this term favours
	// keeping speech shapes as they are. 0: off, as in the paper.
	float identityWeight = 0.0f;
	// Keeping term ‖G(x) − x‖₁ + ‖F(y) − y‖₁, weighted keepWeight · λ (not in the paper): of the
	// maps Eq. 3–5 accept, it prefers the one that changes least, so speech passes through instead of
	// being inverted. 0: off.
	float keepWeight = 0.0f;
	// Generators with a logit skip (not in the paper; nn::MlpF32): G and F start as the identity
	// and learn the change in logit space. Without it the N(0, 0.01) start and the weak cycle term
	// give a G that barely depends on its input (a step of 0.3 in jawOpen moved the happy G's
	// jawOpen by −0.02): the output is the target's typical face, and what the user does besides the
	// lips (a one-sided smile, the brows) is lost. Off: the paper's generators.
	bool logitSkip = false;
	std::uint64_t seed = 1;
	int logEvery = 100; // 0: no log
};

// Losses averaged over the steps since the previous point (minibatch means).
struct LossPoint {
	int step; // steps done so far
	float adversarialG; // mean −log D_Y(G(x)): the non-saturating form of Eq. 4 for G; ln 2 at equilibrium
	float adversarialF; // mean −log D_X(F(y))
	float cycle; // Eq. 3 without λ: mean over batch and dims of |F(G(x)) − x| plus that of |G(F(y)) − y|
	float identity; // the identity and keeping terms with their weights, 0 when off
	float discriminatorX; // D_X's BCE, −mean log D_X(x) − mean log(1 − D_X(F(y))); 2 ln 2 at equilibrium
	float discriminatorY; // D_Y's BCE on y and G(x)
};

// G: X → Y, F: Y → X and their discriminators D_X, D_Y (paper Fig. 4, Eq. 3–5).
class CycleGan
{
public:
	// x: dims × Nx and y: dims × Ny, unpaired samples of the two domains, columns, values in [0, 1]
	// (the generators end in a sigmoid). Starts from fresh networks drawn from s.seed, then runs
	// s.steps steps on minibatches drawn (with replacement) from the same generator: a discriminator
	// step on D_X and D_Y, then a generator step on G and F jointly. onLog, when set, sees each
	// LossPoint as it is added to history(). Throws std::invalid_argument on empty or mismatched data,
	// non-finite values or unusable settings, with a message naming the problem.
	void train(const Eigen::MatrixXf &x, const Eigen::MatrixXf &y, const CycleGanSettings &s,
		   const std::function<void(const LossPoint &)> &onLog = {});

	const TrainableMlp &g() const noexcept { return g_; }
	const TrainableMlp &f() const noexcept { return f_; }
	const TrainableMlp &dX() const noexcept { return dX_; }
	const TrainableMlp &dY() const noexcept { return dY_; }
	const std::vector<LossPoint> &history() const noexcept { return history_; }

private:
	struct StepLosses;
	StepLosses step(const Eigen::MatrixXf &xBatch, const Eigen::MatrixXf &yBatch, const CycleGanSettings &s, std::mt19937_64 &rng);

	TrainableMlp g_, f_, dX_, dY_;
	std::vector<LossPoint> history_;
};

} // namespace moodcam::train
