// Dense box-constrained quadratic programs: min ½xᵀHx − gᵀx subject to lo ≤ x ≤ hi.
//
// Projected Newton (Bertsekas 1982): each step fixes the variables held at a bound by their
// gradient, takes the Newton step on the free ones (Cholesky of H restricted to them) and
// searches along the projected arc (Armijo). H [n×n] must be symmetric positive definite.
// Sizes are compile-time; no heap.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>

namespace moodcam::fit {

struct BoxQpResult {
	int iterations = 0;
	bool converged = false;
	float kktViolation = 0.0f; // largest violation of the optimality conditions (see kktViolation())
};

// Largest violation of the KKT conditions at x: free variables need a zero gradient, variables at
// the lower bound a non-negative one, at the upper bound a non-positive one, and all lie in the box.
template <int N>
float kktViolation(const Eigen::Matrix<float, N, N> &h, const Eigen::Matrix<float, N, 1> &g, const Eigen::Matrix<float, N, 1> &lo,
		   const Eigen::Matrix<float, N, 1> &hi, const Eigen::Matrix<float, N, 1> &x, float boundTolerance = 1e-6f) noexcept
{
	const Eigen::Matrix<float, N, 1> grad = h * x - g;
	float worst = 0.0f;
	for (int i = 0; i < N; ++i) {
		worst = std::max({ worst, lo(i) - x(i), x(i) - hi(i) });
		if (hi(i) - lo(i) <= boundTolerance)
			continue; // pinned: any gradient is optimal
		if (x(i) <= lo(i) + boundTolerance)
			worst = std::max(worst, -grad(i));
		else if (x(i) >= hi(i) - boundTolerance)
			worst = std::max(worst, grad(i));
		else
			worst = std::max(worst, std::fabs(grad(i)));
	}
	return worst;
}

template <int N>
BoxQpResult solveBoxQp(const Eigen::Matrix<float, N, N> &h, const Eigen::Matrix<float, N, 1> &g, const Eigen::Matrix<float, N, 1> &lo,
		       const Eigen::Matrix<float, N, 1> &hi, Eigen::Matrix<float, N, 1> &x, int maxIterations = 30,
		       float tolerance = 1e-5f) noexcept
{
	using Vec = Eigen::Matrix<float, N, 1>;
	using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0, N, N>;
	using Col = Eigen::Matrix<float, Eigen::Dynamic, 1, 0, N, 1>;
	x = x.cwiseMax(lo).cwiseMin(hi);
	const auto cost = [&](const Vec &v) { return 0.5f * v.dot(h * v) - g.dot(v); };
	// Scale of the problem, so the tolerance is relative.
	const float scale = std::max(1.0f, h.diagonal().cwiseAbs().maxCoeff());
	BoxQpResult result;
	std::array<int, N> freeIndex {};
	Mat hf;
	Col step;
	for (result.iterations = 0; result.iterations < maxIterations; ++result.iterations) {
		const Vec grad = h * x - g;
		int nf = 0;
		for (int i = 0; i < N; ++i) {
			const bool atLo = x(i) <= lo(i) && grad(i) > 0.0f, atHi = x(i) >= hi(i) && grad(i) < 0.0f;
			if (!atLo && !atHi)
				freeIndex[nf++] = i;
		}
		if (kktViolation<N>(h, g, lo, hi, x) <= tolerance * scale) {
			result.converged = true;
			break;
		}
		if (nf == 0)
			break;
		hf.resize(nf, nf);
		step.resize(nf);
		for (int a = 0; a < nf; ++a) {
			step(a) = -grad(freeIndex[a]);
			for (int b = 0; b < nf; ++b)
				hf(a, b) = h(freeIndex[a], freeIndex[b]);
		}
		const Eigen::LLT<Mat> llt(hf);
		if (llt.info() != Eigen::Success)
			break;
		step = llt.solve(step);
		// Projected arc search: x(t) = P(x + t·d), halving t until the cost drops enough.
		const float f0 = cost(x);
		float t = 1.0f;
		Vec next = x;
		bool moved = false;
		for (int k = 0; k < 20; ++k, t *= 0.5f) {
			next = x;
			for (int a = 0; a < nf; ++a) {
				const int i = freeIndex[a];
				next(i) = std::clamp(x(i) + t * step(a), lo(i), hi(i));
			}
			// Float slack: near the optimum the decrease falls below the cost's rounding.
			if (cost(next) <= f0 + 1e-4f * grad.dot(next - x) + 1e-6f * std::fabs(f0)) {
				moved = true;
				break;
			}
		}
		if (!moved)
			break;
		x = next;
	}
	result.kktViolation = kktViolation<N>(h, g, lo, hi, x);
	result.converged = result.converged || result.kktViolation <= tolerance * scale;
	return result;
}

} // namespace moodcam::fit
