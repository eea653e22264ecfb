// Loading the CycleGAN pairs and running them, directly or relayed through neutral.
#include "core/transform/expression_mapper.hpp"

namespace moodcam::transform {

namespace {

constexpr int kHidden = 3;

int index(Expression e) { return static_cast<int>(e); }

} // namespace

std::string pairTensorName(Expression t, const char *what) { return std::string(expressionName(t)) + "." + what; }

Result<ExpressionMapper> ExpressionMapper::load(const nn::ModelFile &file, const nn::KernelSet &kernels)
{
	ExpressionMapper mapper;
	constexpr int n = fit::kNumExpressions;
	int loaded = 0;
	for (int t = 1; t < kNumTargetExpressions; ++t) {
		const auto target = static_cast<Expression>(t);
		if (!file.find(pairTensorName(target, "g.l0.weight"))) {
			for (const char *part : { "f.l0.weight", "dx.l0.weight", "dy.l0.weight", "mean_x", "mean_y", "floor" })
				if (file.find(pairTensorName(target, part))) {
					mapper.incomplete_.push_back(target); // the rest of a pair, without its generator
					break;
				}
			continue;
		}
		auto g = nn::MlpS8::load(file, pairTensorName(target, "g"), n, n, kernels);
		if (!g)
			return g.status();
		auto f = nn::MlpS8::load(file, pairTensorName(target, "f"), n, n, kernels);
		if (!f)
			return f.status();
		auto dx = nn::MlpS8::load(file, pairTensorName(target, "dx"), n, 1, kernels);
		if (!dx)
			return dx.status();
		auto dy = nn::MlpS8::load(file, pairTensorName(target, "dy"), n, 1, kernels);
		if (!dy)
			return dy.status();
		for (const nn::MlpS8 *net : { &*g, &*f, &*dx, &*dy })
			if (net->layerCount() != kHidden + 1)
				return invalidArgument("model '" + file.source() + "': the " + expressionName(target) + " networks have " +
						       std::to_string(net->layerCount()) + " layers, expected " +
						       std::to_string(kHidden + 1));
		auto meanX = nn::readFloats(file, pairTensorName(target, "mean_x"), { n });
		if (!meanX)
			return meanX.status();
		auto meanY = nn::readFloats(file, pairTensorName(target, "mean_y"), { n });
		if (!meanY)
			return meanY.status();
		Pair pair { std::move(*g),
			    std::move(*f),
			    std::move(*dx),
			    std::move(*dy),
			    Eigen::Map<const ExpressionVector>(meanX->data()),
			    Eigen::Map<const ExpressionVector>(meanY->data()) };
		if (file.find(pairTensorName(target, "floor"))) {
			auto floor = nn::readFloats(file, pairTensorName(target, "floor"), { n });
			if (!floor)
				return floor.status();
			pair.floor = Eigen::Map<const ExpressionVector>(floor->data());
			if (!(pair.floor.array() >= 0.0f).all() || !(pair.floor.array() <= 1.0f).all())
				return invalidArgument("model '" + file.source() + "': tensor '" + pairTensorName(target, "floor") +
						       "' holds a weight outside 0..1");
		}
		if (loaded == 0)
			mapper.neutralMean_ = pair.meanX;
		mapper.pairs_[t].emplace(std::move(pair));
		++loaded;
	}
	if (loaded == 0)
		return invalidArgument("model '" + file.source() + "' holds no expression mapping (no '<target>.g' networks)");
	return mapper;
}

std::string ExpressionMapper::targetList() const
{
	std::string list = expressionName(Expression::Neutral);
	for (int t = 1; t < kNumTargetExpressions; ++t)
		if (pairs_[t])
			list += std::string(", ") + expressionName(static_cast<Expression>(t));
	return list;
}

bool ExpressionMapper::has(Expression target) const noexcept
{
	return target == Expression::Neutral || (index(target) < kNumTargetExpressions && pairs_[index(target)].has_value());
}

const ExpressionVector &ExpressionMapper::meanOf(Expression domain) const noexcept
{
	return domain == Expression::Neutral || !has(domain) ? neutralMean_ : pairs_[index(domain)]->meanY;
}

bool ExpressionMapper::map(Expression source, Expression target, const ExpressionVector &v, ExpressionVector &out,
			   float &confidence) noexcept
{
	out = v;
	confidence = 0.0f;
	if (!canMap(source, target))
		return false;
	if (source == target) {
		confidence = 1.0f;
		return true;
	}
	ExpressionVector neutral = v;
	if (source != Expression::Neutral) {
		Pair &from = *pairs_[index(source)];
		from.f.run(v.data(), neutral.data());
		if (target == Expression::Neutral) {
			out = neutral;
			from.dx.run(out.data(), &confidence);
			return true;
		}
	}
	Pair &to = *pairs_[index(target)];
	to.g.run(neutral.data(), out.data());
	out = out.cwiseMax(to.floor);
	to.dy.run(out.data(), &confidence);
	return true;
}

bool ExpressionMapper::mapLinear(Expression source, Expression target, const ExpressionVector &v, ExpressionVector &out) const noexcept
{
	out = v;
	if (!canMap(source, target))
		return false;
	if (source != Expression::Neutral && source != target)
		out += pairs_[index(source)]->meanX - pairs_[index(source)]->meanY;
	if (target != Expression::Neutral && source != target)
		out += pairs_[index(target)]->meanY - pairs_[index(target)]->meanX;
	out = out.cwiseMax(0.0f).cwiseMin(1.0f);
	return true;
}

} // namespace moodcam::transform
