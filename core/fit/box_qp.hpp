// Dense box-constrained quadratic programs: min ½xᵀHx − gᵀx subject to lo ≤ x ≤ hi.
//
// Projected Newton (Bertsekas 1982): each step fixes the variables held at a bound by their
// gradient, takes the Newton step on the free ones (Cholesky of H restricted to them) and
// searches along the projected arc (Armijo); where the arc gives no descent, it steps along the
// Newton direction to the first bound instead (an active-set step). H [n×n] must be symmetric positive definite.
// Scalar is float, or double for stiff problems; sizes are compile-time; no heap.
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
template <int N, typename Scalar = float>
Scalar kktViolation(const Eigen::Matrix<Scalar, N, N> &h, const Eigen::Matrix<Scalar, N, 1> &g, const Eigen::Matrix<Scalar, N, 1> &lo,
		    const Eigen::Matrix<Scalar, N, 1> &hi, const Eigen::Matrix<Scalar, N, 1> &x,
		    Scalar boundTolerance = Scalar(1e-6)) noexcept
{
	const Eigen::Matrix<Scalar, N, 1> grad = h * x - g;
	Scalar worst = 0;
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

template <int N, typename Scalar = float>
BoxQpResult solveBoxQp(const Eigen::Matrix<Scalar, N, N> &h, const Eigen::Matrix<Scalar, N, 1> &g, const Eigen::Matrix<Scalar, N, 1> &lo,
		       const Eigen::Matrix<Scalar, N, 1> &hi, Eigen::Matrix<Scalar, N, 1> &x, int maxIterations = 30,
		       Scalar tolerance = Scalar(1e-5)) noexcept
{
	using Vec = Eigen::Matrix<Scalar, N, 1>;
	using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, 0, N, N>;
	using Col = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, N, 1>;
	x = x.cwiseMax(lo).cwiseMin(hi);
	const auto cost = [&](const Vec &v) { return Scalar(0.5) * v.dot(h * v) - g.dot(v); };
	// Scale of the problem, so the tolerance is relative.
	const Scalar scale = std::max(Scalar(1), h.diagonal().cwiseAbs().maxCoeff());
	BoxQpResult result;
	std::array<int, N> freeIndex {};
	std::array<bool, N> held {};
	constexpr Scalar kSlack = sizeof(Scalar) == sizeof(float) ? Scalar(1e-6) : Scalar(1e-13);
	Mat hf;
	Col step;
	for (result.iterations = 0; result.iterations < maxIterations; ++result.iterations) {
		const Vec grad = h * x - g;
		if (kktViolation<N, Scalar>(h, g, lo, hi, x) <= tolerance * scale) {
			result.converged = true;
			break;
		}
		held.fill(false);
		bool moved = false;
		// Each attempt that cannot move holds one more variable on its bound (at most N).
		for (int attempt = 0; attempt < N && !moved; ++attempt) {
			int nf = 0;
			for (int i = 0; i < N; ++i) {
				const bool atLo = x(i) <= lo(i) && grad(i) > 0, atHi = x(i) >= hi(i) && grad(i) < 0;
				if (!atLo && !atHi && !held[i])
					freeIndex[nf++] = i;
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
			const Scalar f0 = cost(x);
			Scalar t = 1;
			Vec next = x;
			for (int k = 0; k < 20; ++k, t *= Scalar(0.5)) {
				next = x;
				for (int a = 0; a < nf; ++a) {
					const int i = freeIndex[a];
					next(i) = std::clamp(x(i) + t * step(a), lo(i), hi(i));
				}
				// Rounding slack: near the optimum the decrease falls below the cost's rounding.
				if (cost(next) <= f0 + Scalar(1e-4) * grad.dot(next - x) + kSlack * std::abs(f0)) {
					moved = true;
					break;
				}
			}
			if (moved) {
				x = next;
				break;
			}
			// The projection spoilt the descent (a stiff H couples a clipped variable to the
			// rest). Along d itself the cost falls up to the first bound in the way: go there,
			// or, if that bound is where the variable already is, hold it and solve again.
			Scalar reach = 1;
			int blocking = -1;
			for (int a = 0; a < nf; ++a) {
				const int i = freeIndex[a];
				const Scalar room =
					step(a) > 0 ? (hi(i) - x(i)) / step(a) : (step(a) < 0 ? (lo(i) - x(i)) / step(a) : reach);
				if (room < reach)
					reach = room, blocking = a;
			}
			if (blocking < 0 || reach <= Scalar(0)) {
				if (blocking < 0)
					break;
				held[freeIndex[blocking]] = true;
				continue;
			}
			for (int a = 0; a < nf; ++a) {
				const int i = freeIndex[a];
				x(i) = std::clamp(x(i) + reach * step(a), lo(i), hi(i));
			}
			const int b = freeIndex[blocking];
			x(b) = step(blocking) > 0 ? hi(b) : lo(b);
			moved = true;
		}
		if (!moved)
			break;
	}
	result.kktViolation = static_cast<float>(kktViolation<N, Scalar>(h, g, lo, hi, x));
	result.converged = result.converged || result.kktViolation <= tolerance * scale;
	return result;
}

} // namespace moodcam::fit
