// Softmax regression by full-batch gradient descent (the data are a few ten thousand 53-vectors).
#include "tools/train/domain_classifier.hpp"

namespace moodcam::train {

namespace {

constexpr int kClasses = kNumTargetExpressions;

Eigen::MatrixXf softmaxColumns(const Eigen::MatrixXf &logits)
{
	Eigen::MatrixXf p = logits;
	for (Eigen::Index c = 0; c < p.cols(); ++c) {
		p.col(c).array() -= p.col(c).maxCoeff();
		p.col(c) = p.col(c).array().exp().matrix();
		p.col(c) /= p.col(c).sum();
	}
	return p;
}

} // namespace

DomainClassifier DomainClassifier::train(const Eigen::MatrixXf &x, const std::vector<Expression> &labels, int iterations, float l2)
{
	const Eigen::Index n = x.cols(), d = x.rows();
	Eigen::MatrixXf xa(d + 1, n);
	xa.topRows(d) = x;
	xa.row(d).setOnes();
	Eigen::MatrixXf target = Eigen::MatrixXf::Zero(kClasses, n);
	DomainClassifier c;
	c.seen_.assign(kClasses, false);
	for (Eigen::Index i = 0; i < n; ++i) {
		const int k = static_cast<int>(labels[i]);
		target(k, i) = 1.0f;
		c.seen_[k] = true;
	}
	c.w_ = Eigen::MatrixXf::Zero(kClasses, d + 1);
	Eigen::MatrixXf velocity = Eigen::MatrixXf::Zero(kClasses, d + 1);
	// Inputs are in [0, 1]: a fixed step converges without feature scaling.
	const float rate = 2.0f, momentum = 0.9f;
	for (int it = 0; it < iterations; ++it) {
		const Eigen::MatrixXf p = softmaxColumns(c.w_ * xa);
		Eigen::MatrixXf grad = (p - target) * xa.transpose() / static_cast<float>(n);
		grad.leftCols(d) += 2.0f * l2 * c.w_.leftCols(d);
		velocity = momentum * velocity - rate * grad;
		c.w_ += velocity;
	}
	for (int k = 0; k < kClasses; ++k)
		if (!c.seen_[k])
			c.w_.row(k).setZero(), c.w_(k, d) = -1e4f;
	return c;
}

Eigen::VectorXf DomainClassifier::probabilities(const Eigen::VectorXf &v) const
{
	Eigen::VectorXf xa(v.size() + 1);
	xa << v, 1.0f;
	return softmaxColumns(w_ * xa);
}

Expression DomainClassifier::classify(const Eigen::VectorXf &v) const
{
	Eigen::Index best = 0;
	probabilities(v).maxCoeff(&best);
	return static_cast<Expression>(best);
}

float DomainClassifier::fractionLabelled(const Eigen::MatrixXf &x, Expression domain) const
{
	int hits = 0;
	for (Eigen::Index i = 0; i < x.cols(); ++i)
		hits += classify(x.col(i)) == domain;
	return x.cols() ? static_cast<float>(hits) / static_cast<float>(x.cols()) : 0.0f;
}

} // namespace moodcam::train
