// Which expression domain a blendshape vector looks like: multinomial logistic regression, trained
// apart from the CycleGAN (its discriminators only ever see two domains), to judge the mappings.
#pragma once

#include "core/base/expression.hpp"

#include <Eigen/Core>

#include <vector>

namespace moodcam::train {

class DomainClassifier
{
public:
	// x [53 × N] samples as columns, labels[i] the domain of column i. Full-batch gradient
	// descent with momentum on the mean cross-entropy plus l2 · ‖W‖²; deterministic.
	static DomainClassifier train(const Eigen::MatrixXf &x, const std::vector<Expression> &labels, int iterations = 600,
				      float l2 = 1e-4f);

	// P(domain | v) over kNumTargetExpressions domains (those never seen in training get ~0).
	Eigen::VectorXf probabilities(const Eigen::VectorXf &v) const;
	Expression classify(const Eigen::VectorXf &v) const;
	// Fraction of the columns of x classified as `domain`.
	float fractionLabelled(const Eigen::MatrixXf &x, Expression domain) const;

private:
	Eigen::MatrixXf w_; // [classes × (53 + 1)], last column the bias
	std::vector<bool> seen_;
};

} // namespace moodcam::train
