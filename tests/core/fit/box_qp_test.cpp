// The box-constrained QP solver: KKT conditions on random problems, and the exact answer where
// it can be found by trying every active set.
#include "core/fit/box_qp.hpp"

#include <gtest/gtest.h>

#include <random>

namespace moodcam::fit {
namespace {

template <int N> struct Problem {
	Eigen::Matrix<float, N, N> h;
	Eigen::Matrix<float, N, 1> g, lo, hi;
};

// H = AᵀA + εI with a spread of eigenvalues, g pushing some variables past their bounds.
template <int N> Problem<N> randomProblem(std::mt19937 &rng, float conditioning)
{
	std::normal_distribution<float> n01;
	Problem<N> p;
	Eigen::Matrix<float, N, N> a;
	for (int i = 0; i < N; ++i)
		for (int j = 0; j < N; ++j)
			a(i, j) = n01(rng) * (j % 3 == 0 ? conditioning : 1.0f);
	p.h = a.transpose() * a + 0.05f * Eigen::Matrix<float, N, N>::Identity();
	for (int i = 0; i < N; ++i) {
		p.g(i) = 4.0f * n01(rng);
		p.lo(i) = 0.0f;
		p.hi(i) = 1.0f;
	}
	return p;
}

TEST(BoxQp, SatisfiesKktOnRandomProblems)
{
	std::mt19937 rng(3);
	int bound = 0;
	for (int trial = 0; trial < 200; ++trial) {
		auto p = randomProblem<53>(rng, trial % 2 ? 10.0f : 1.0f);
		Eigen::Matrix<float, 53, 1> x = Eigen::Matrix<float, 53, 1>::Constant(0.5f);
		const BoxQpResult r = solveBoxQp<53>(p.h, p.g, p.lo, p.hi, x, 50);
		ASSERT_TRUE(r.converged) << "trial " << trial << " violation " << r.kktViolation;
		EXPECT_LE(kktViolation<53>(p.h, p.g, p.lo, p.hi, x), 1e-3f * p.h.diagonal().maxCoeff()) << trial;
		bound += static_cast<int>(((x.array() == 0.0f) || (x.array() == 1.0f)).count());
	}
	// The problems really exercise the bounds.
	EXPECT_GT(bound, 200 * 5);
}

TEST(BoxQp, MatchesEveryActiveSetOnSmallProblems)
{
	std::mt19937 rng(5);
	for (int trial = 0; trial < 300; ++trial) {
		auto p = randomProblem<3>(rng, 1.0f);
		Eigen::Vector3f x = Eigen::Vector3f::Zero();
		solveBoxQp<3>(p.h, p.g, p.lo, p.hi, x);
		// Each variable free, at 0 or at 1: 27 candidates; the best feasible one is the optimum.
		float best = std::numeric_limits<float>::infinity();
		Eigen::Vector3f bestX = Eigen::Vector3f::Zero();
		for (int code = 0; code < 27; ++code) {
			int state[3] = { code % 3, (code / 3) % 3, code / 9 };
			Eigen::Vector3f fixed = Eigen::Vector3f::Zero();
			std::vector<int> freeVars;
			for (int i = 0; i < 3; ++i) {
				if (state[i] == 0)
					freeVars.push_back(i);
				else
					fixed(i) = state[i] == 1 ? 0.0f : 1.0f;
			}
			Eigen::Vector3f c = fixed;
			if (!freeVars.empty()) {
				const int n = static_cast<int>(freeVars.size());
				Eigen::MatrixXf hf(n, n);
				Eigen::VectorXf rhs(n);
				for (int a = 0; a < n; ++a) {
					rhs(a) = p.g(freeVars[a]) - p.h.row(freeVars[a]).dot(fixed);
					for (int b = 0; b < n; ++b)
						hf(a, b) = p.h(freeVars[a], freeVars[b]);
				}
				const Eigen::VectorXf s = hf.ldlt().solve(rhs);
				for (int a = 0; a < n; ++a)
					c(freeVars[a]) = s(a);
			}
			if ((c.array() < -1e-6f).any() || (c.array() > 1.0f + 1e-6f).any())
				continue;
			const float cost = 0.5f * c.dot(p.h * c) - p.g.dot(c);
			if (cost < best)
				best = cost, bestX = c;
		}
		EXPECT_LE((x - bestX).cwiseAbs().maxCoeff(), 1e-3f) << "trial " << trial;
	}
}

TEST(BoxQp, UnboundedVariablesAndFixedOnes)
{
	// Pose-like free variables (±inf) beside boxed ones, and a variable pinned by lo = hi.
	constexpr float kInf = std::numeric_limits<float>::infinity();
	Eigen::Matrix<float, 4, 4> h = Eigen::Matrix<float, 4, 4>::Identity() * 2.0f;
	h(0, 1) = h(1, 0) = 0.5f;
	Eigen::Vector4f g(10.0f, -3.0f, 5.0f, 7.0f), lo(-kInf, 0.0f, 0.0f, 0.0f), hi(kInf, 1.0f, 1.0f, 0.0f);
	Eigen::Vector4f x = Eigen::Vector4f::Zero();
	const BoxQpResult r = solveBoxQp<4>(h, g, lo, hi, x);
	EXPECT_TRUE(r.converged);
	EXPECT_FLOAT_EQ(x(1), 0.0f); // pushed below 0
	EXPECT_FLOAT_EQ(x(2), 1.0f); // pushed above 1
	EXPECT_FLOAT_EQ(x(3), 0.0f); // pinned
	EXPECT_NEAR(x(0), 5.0f, 1e-4f); // free: 2·x0 + 0.5·x1 = 10
}

} // namespace
} // namespace moodcam::fit
