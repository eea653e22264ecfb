// The expression mapping (paper §4): per target expression the CycleGAN pair trained offline,
// run as int8 MLPs; mappings between two non-neutral expressions relay through neutral.
//
// The bundle (expression_maps.mcm) holds, for every target T it knows (lower-case name, "happy"):
//   T.g   G: neutral → T        53 → 100 → 100 → 100 → 53 (mlp.hpp tensors)
//   T.f   F: T → neutral        53 → … → 53
//   T.dx  D_X: neutral is real  53 → … → 1
//   T.dy  D_Y: T is real        53 → … → 1
//   T.mean_x, T.mean_y          F32 [53], the domains' mean vectors X̄, Ȳ (the linear baseline, Eq. 7)
//   T.floor (optional)          F32 [53] in 0..1, the least of each shape the target shows:
//                               G's output is raised to it, max(G(v), floor). G learnt from our
//                               synthetic faces draws some targets too faintly to be seen on real
//                               ones; the floor is what a person (and an independent classifier)
//                               needs to see to tell the target. Intensity scales it with the rest.
#pragma once

#include "core/base/expression.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/nn/mlp.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace moodcam::transform {

using fit::ExpressionVector;

// The tensor name of `what` ("g", "mean_x") for target `t`: "happy.g".
std::string pairTensorName(Expression t, const char *what);

class ExpressionMapper
{
public:
	// Every pair the bundle holds (at least one); a pair with a missing or bad network is an
	// error naming the file, the tensor and the problem.
	static Result<ExpressionMapper> load(const nn::ModelFile &file, const nn::KernelSet &kernels);

	// Neutral always; another target when its pair is in the bundle.
	bool has(Expression target) const noexcept;
	// Whether source → target can be mapped (both ends known, relaying through neutral).
	bool canMap(Expression source, Expression target) const noexcept { return has(source) && has(target); }

	// v in the source domain → out in the target's; confidence = the target's discriminator on
	// out (D_Y for a target, D_X of the source's pair for neutral; 1 when source == target).
	// Source and target non-neutral and different: F_source, then G_target (sad → neutral → angry).
	// A target's output is at least its floor.
	// False (out = v, confidence 0) when canMap() is false.
	bool map(Expression source, Expression target, const ExpressionVector &v, ExpressionVector &out, float &confidence) noexcept;
	// The paper's linear baseline (Eq. 7): y = x − X̄ + Ȳ, clamped to [0, 1], relayed the same way.
	bool mapLinear(Expression source, Expression target, const ExpressionVector &v, ExpressionVector &out) const noexcept;

	const ExpressionVector &meanOf(Expression domain) const noexcept;
	// The targets it maps, for messages: "neutral, happy, sad".
	std::string targetList() const;
	// Targets the bundle holds a part of a pair for, but not the generator: not mapped.
	const std::vector<Expression> &incomplete() const noexcept { return incomplete_; }

private:
	struct Pair {
		nn::MlpS8 g, f, dx, dy;
		ExpressionVector meanX, meanY;
		ExpressionVector floor = ExpressionVector::Zero();
	};
	std::array<std::optional<Pair>, kNumTargetExpressions> pairs_;
	ExpressionVector neutralMean_ = ExpressionVector::Zero();
	std::vector<Expression> incomplete_;
};

} // namespace moodcam::transform
