// Block coordinate descent of the face fit: Gauss-Newton pose, linear identity, box-constrained expression.
#include "core/fit/face_fitter.hpp"

#include "core/face/face_tracker.hpp"
#include "core/fit/box_qp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace moodcam::fit {

namespace {

constexpr float kDeg = 180.0f / std::numbers::pi_v<float>;
const Eigen::Matrix3f kFlip = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal();

// d(projection)/d(camera point) [2×3] for p = f·(x/z, y/z).
Eigen::Matrix<float, 2, 3> projectionJacobian(const Eigen::Vector3f &p, float f) noexcept
{
	const float iz = 1.0f / p.z();
	Eigen::Matrix<float, 2, 3> a;
	a << f * iz, 0.0f, -f * p.x() * iz * iz, 0.0f, f * iz, -f * p.y() * iz * iz;
	return a;
}

Eigen::Matrix3f skew(const Eigen::Vector3f &v) noexcept
{
	Eigen::Matrix3f s;
	s << 0.0f, -v.z(), v.y(), v.z(), 0.0f, -v.x(), -v.y(), v.x(), 0.0f;
	return s;
}

} // namespace

void eulerDegrees(const Eigen::Matrix3f &rotation, float &yawDeg, float &pitchDeg, float &rollDeg) noexcept
{
	const Eigen::Matrix3f m = kFlip * rotation;
	yawDeg = std::asin(std::clamp(-m(2, 0), -1.0f, 1.0f)) * kDeg;
	pitchDeg = std::atan2(m(2, 1), m(2, 2)) * kDeg;
	rollDeg = std::atan2(m(1, 0), m(0, 0)) * kDeg;
}

Eigen::Matrix3f rotationFromEuler(float yawDeg, float pitchDeg, float rollDeg) noexcept
{
	using Eigen::AngleAxisf;
	const Eigen::Matrix3f m =
		(AngleAxisf(rollDeg / kDeg, Eigen::Vector3f::UnitZ()) * AngleAxisf(yawDeg / kDeg, Eigen::Vector3f::UnitY()) *
		 AngleAxisf(pitchDeg / kDeg, Eigen::Vector3f::UnitX()))
			.toRotationMatrix();
	return kFlip * m;
}

ContourPoint silhouettePoint(const Eigen::Vector3f *positions, const Eigen::Vector3f *normals, int count) noexcept
{
	// facing < 0: the surface faces the camera; the silhouette is where it changes sign.
	const auto facing = [&](int k) { return normals[k].dot(positions[k].normalized()); };
	float previous = facing(0);
	if (previous >= 0.0f)
		return { 0, 0.0f };
	for (int k = 1; k < count; ++k) {
		const float s = facing(k);
		if (s >= 0.0f)
			return { k - 1, previous / (previous - s) };
		previous = s;
	}
	return { count - 1, 0.0f };
}

Status FaceFitter::configure(const FaceModel &model, const FitSettings &settings, int width, int height)
{
	if (width <= 0 || height <= 0)
		return invalidArgument("face fit: frame size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
	if (settings.rounds < 1 || settings.poseIterations < 1 || settings.expressionIterations < 1 || settings.initFrames < 1)
		return invalidArgument("face fit: rounds, iterations and init frames must be at least 1");

	if (!(settings.focalPx >= 0.0f) || !(settings.expressionPrior >= 0.0f) || !(settings.temporalPrior >= 0.0f) ||
	    !(settings.identityPrior > 0.0f) || !(settings.contourWeight > 0.0f))
		return invalidArgument("face fit: focal length and priors must be non-negative (identity prior positive)");
	if (Status s = model.validate(); !s)
		return s.withContext("face fit");
	settings_ = settings;
	width_ = width;
	height_ = height;
	identityCount_ = model.identityCount;
	cx_ = 0.5f * static_cast<float>(width - 1);
	cy_ = 0.5f * static_cast<float>(height - 1);

	model_ = &model;
	const auto addPoint = [&](int vertex) {
		Point p;
		p.neutral = model.neutral[vertex];
		for (int j = 0; j < kNumExpressions; ++j)
			p.expression.col(j) = model.expressionDelta(j, vertex);
		p.identity.setZero();
		for (int i = 0; i < identityCount_; ++i)
			p.identity.col(i) = model.identityDelta(i, vertex);
		p.base = p.neutral;
		points_.push_back(p);
		return static_cast<int>(points_.size()) - 1;
	};
	points_.clear();
	for (int l = 0; l < kNumLandmarks; ++l)
		addPoint(model.landmarkVertices[l]);
	for (int j = 0; j < kNumContourLandmarks; ++j) {
		contourCount_[j] = 0;
		for (int c : model.contourCandidates[j])
			if (c >= 0)
				contourPoints_[j][contourCount_[j]++] = addPoint(c);
	}
	// The triangles around each contour candidate, over the vertices they share.
	std::vector<std::vector<int>> vertexTriangles(model.vertexCount);
	for (int t = 0; t < static_cast<int>(model.triangles.size()); ++t)
		for (int i : model.triangles[t])
			vertexTriangles[i].push_back(t);
	std::vector<int> ringIndex(model.vertexCount, -1);
	ring_.clear();
	ringTriangles_.clear();
	ringTriangleStart_.assign(1, 0);
	for (int j = 0; j < kNumContourLandmarks; ++j)
		for (int c : model.contourCandidates[j]) {
			if (c < 0)
				continue;
			for (int t : vertexTriangles[c]) {
				std::array<int, 3> tri {};
				for (int k = 0; k < 3; ++k) {
					const int v = model.triangles[t][k];
					if (ringIndex[v] < 0) {
						RingVertex r;
						r.vertex = v;
						r.base = model.neutral[v];
						for (int e = 0; e < kNumExpressions; ++e)
							r.expression.col(e) = model.expressionDelta(e, v);
						ringIndex[v] = static_cast<int>(ring_.size());
						ring_.push_back(r);
					}
					tri[k] = ringIndex[v];
				}
				ringTriangles_.push_back(tri);
			}
			ringTriangleStart_.push_back(static_cast<int>(ringTriangles_.size()));
		}
	ringShape_.assign(ring_.size(), Eigen::Vector3f::Zero());
	ringShapeStamp_.assign(ring_.size(), 0);
	ringStamp_ = 0;
	blendedFirst_ = static_cast<int>(points_.size());
	for (int j = 0; j < kNumContourLandmarks; ++j)
		addPoint(model.landmarkVertices[j]);
	for (int l = 0; l < kNumLandmarks; ++l)
		weight_[l] = l <= ibug::kJawLast ? settings.contourWeight : 1.0f;
	// λ₁ per shape in proportion to how far the shape moves the landmark vertices (the norm of
	// their 3D displacements on the average face), relative to the average shape: eyeSquint pays
	// 0.15 of the average, eyeBlink 0.53, jawForward 1.7, jawOpen 6.4. At one price for all, a
	// shape that moves the landmarks little never paid its way and stayed at 0. In 3D, not as seen
	// from the front: priced by its x, y motion alone, jawForward cost 0.39 and stood in for a
	// sideways jaw on a turned head (jawLeft 0.6 at 30° yaw was fitted as 0.01).
	ExpressionVector reach;
	for (int j = 0; j < kNumExpressions; ++j) {
		float s2 = 0.0f;
		for (int l = 0; l < kNumLandmarks; ++l)
			s2 += points_[l].expression.col(j).squaredNorm();
		reach(j) = std::sqrt(s2);
	}
	sparsityScale_ = reach / std::max(reach.mean(), 1e-6f);
	for (int j = 0; j < kNumExpressions; ++j) {
		const bool free = settings.fitGaze || model.expressionNames[j].rfind("eyeLook", 0) != 0;
		lo_(j) = 0.0f;
		hi_(j) = free ? 1.0f : 0.0f;
	}

	smileShapes_ = { model.expressionIndex("mouthSmile_L"), model.expressionIndex("mouthSmile_R") };

	for (int k = 0; k < kFocalCandidates; ++k)
		focalCandidates_[k] = static_cast<float>(width) * 0.4f * std::pow(7.5f, static_cast<float>(k) / (kFocalCandidates - 1));
	reset();
	return {};
}

void FaceFitter::reset() noexcept
{
	rotation_ = kFlip;
	translation_ = Eigen::Vector3f(0.0f, 0.0f, 60.0f);
	focal_ = settings_.focalPx > 0.0f ? settings_.focalPx : static_cast<float>(width_);
	expression_.setZero();
	previous_.setZero();
	identity_.setZero();
	identityH_.setZero();
	identityG_.setZero();
	focalError_.fill(0.0);
	tracking_ = false;
	framesSeen_ = 0;
	for (int l = 0; l < kNumLandmarks; ++l)
		active_[l] = l;
	neutralOffset_.fill(Eigen::Vector3f::Zero());
	neutralSampleCount_ = 0;
	updateBases(true);
}

void FaceFitter::sampleNeutral(const Landmarks &q) noexcept
{
	const int frames = std::min({ settings_.neutralFrames, settings_.initFrames, kMaxNeutralFrames });
	if (frames <= 0 || framesSeen_ < settings_.initFrames - frames)
		return;
	// The image residual of each landmark with the expression at rest, taken back to the model at
	// the point's depth: P = R·S + T, so a small image shift r is R^T·(r·z/f, 0) in the model.
	const int k = neutralSampleCount_++;
	for (int l = 0; l < kNumLandmarks; ++l) {
		const Eigen::Vector3f p = rotation_ * points_[active_[l]].base + translation_;
		const Eigen::Vector2f r(q[l].x - (focal_ * p.x() / p.z() + cx_), q[l].y - (focal_ * p.y() / p.z() + cy_));
		const Eigen::Vector3f camera(r.x() * p.z() / focal_, r.y() * p.z() / focal_, 0.0f);
		neutralSamples_[l][k] = rotation_.transpose() * camera;
	}
	if (framesSeen_ + 1 < settings_.initFrames)
		return;
	for (int l = 0; l < kNumLandmarks; ++l)
		for (int c = 0; c < 3; ++c) {
			std::array<float, kMaxNeutralFrames> v {};
			for (int i = 0; i < neutralSampleCount_; ++i)
				v[i] = neutralSamples_[l][i](c);
			std::nth_element(v.begin(), v.begin() + neutralSampleCount_ / 2, v.begin() + neutralSampleCount_);
			neutralOffset_[l](c) = v[neutralSampleCount_ / 2];
		}
	// What the expression held of the person's own face is theirs now: start the tracked one at rest.
	expression_.setZero();
	if (settings_.keepHeldSmile)
		keepSmile();
}

void FaceFitter::keepSmile() noexcept
{
	if (smileShapes_[0] < 0 || smileShapes_[1] < 0)
		return;
	// In the image plane (the offsets have no depth there): min Σ |o_l − Σ_j a_j·s_jl|² over the
	// mouth's landmarks, 0 ≤ a_j ≤ 1.
	Eigen::Matrix2f h = Eigen::Matrix2f::Zero();
	Eigen::Vector2f g = Eigen::Vector2f::Zero();
	for (int l = ibug::kMouthRight; l < kNumLandmarks; ++l) {
		const Eigen::Vector2f o = (rotation_ * neutralOffset_[l]).head<2>();
		Eigen::Matrix2f s;
		for (int j = 0; j < 2; ++j)
			s.col(j) = (rotation_ * points_[active_[l]].expression.col(smileShapes_[j])).head<2>();
		h += s.transpose() * s;
		g += s.transpose() * o;
	}
	if (!(h.determinant() > 1e-12f))
		return;
	Eigen::Vector2f a = h.ldlt().solve(g);
	// Two unknowns: where one leaves the box, hold it at its bound and solve for the other.
	for (int j = 0; j < 2; ++j) {
		if (a(j) >= 0.0f && a(j) <= 1.0f)
			continue;
		const int o = 1 - j;
		a(j) = std::clamp(a(j), 0.0f, 1.0f);
		a(o) = std::clamp((g(o) - h(o, j) * a(j)) / h(o, o), 0.0f, 1.0f);
	}
	for (int l = 0; l < kNumLandmarks; ++l)
		for (int j = 0; j < 2; ++j)
			neutralOffset_[l] -= a(j) * points_[active_[l]].expression.col(smileShapes_[j]);
	for (int j = 0; j < 2; ++j)
		expression_(smileShapes_[j]) = a(j);
}

void FaceFitter::updateBases(bool ring) noexcept
{
	for (Point &p : points_)
		p.base = p.neutral + p.identity * identity_;
	if (!ring)
		return;
	const FaceModel &m = *model_;
	for (RingVertex &r : ring_) {
		r.base = m.neutral[r.vertex];
		for (int i = 0; i < identityCount_; ++i)
			r.base += identity_(i) * m.identityDelta(i, r.vertex);
	}
}

void FaceFitter::shapePoints(const ExpressionVector &v) noexcept
{
	for (int l = 0; l < kNumLandmarks; ++l) {
		const Point &p = points_[active_[l]];
		shape_[l] = p.base + neutralOffset_[l] + p.expression * v;
	}
}

void FaceFitter::chooseContour() noexcept
{
	if (!settings_.slidingContour)
		return;
	// The vertices around the candidates as they are this frame, each worked out when first needed;
	// only the shapes acting count.
	std::array<int, kNumExpressions> acting {};
	int actingCount = 0;
	for (int e = 0; e < kNumExpressions; ++e)
		if (expression_(e) != 0.0f)
			acting[actingCount++] = e;
	if (++ringStamp_ == 0) { // wrapped: no stamp may look current
		std::fill(ringShapeStamp_.begin(), ringShapeStamp_.end(), 0u);
		ringStamp_ = 1;
	}
	const auto ringPoint = [&](int i) -> const Eigen::Vector3f & {
		if (ringShapeStamp_[i] != ringStamp_) {
			Eigen::Vector3f x = ring_[i].base;
			for (int a = 0; a < actingCount; ++a)
				x += expression_(acting[a]) * ring_[i].expression.col(acting[a]);
			ringShape_[i] = x;
			ringShapeStamp_[i] = ringStamp_;
		}
		return ringShape_[i];
	};
	std::array<Eigen::Vector3f, kMaxContourCandidates> pos, nrm;
	int rowFirst = 0; // index of the row's first candidate over every row's candidates
	for (int j = 0; j < kNumContourLandmarks; ++j) {
		const int n = contourCount_[j];
		// From the front of the face to the first candidate facing away: the rest is not needed.
		int seen = 0;
		while (seen < n) {
			const int c = seen++;
			const Point &p = points_[contourPoints_[j][c]];
			pos[c] = rotation_ * (p.base + p.expression * expression_) + translation_;
			Eigen::Vector3f normal = Eigen::Vector3f::Zero(); // area-weighted, like the renderer's
			for (int t = ringTriangleStart_[rowFirst + c]; t < ringTriangleStart_[rowFirst + c + 1]; ++t) {
				const std::array<int, 3> &tri = ringTriangles_[t];
				const Eigen::Vector3f &a = ringPoint(tri[0]);
				normal += (ringPoint(tri[1]) - a).cross(ringPoint(tri[2]) - a);
			}
			nrm[c] = rotation_ * normal.normalized();
			if (nrm[c].dot(pos[c].normalized()) >= 0.0f)
				break;
		}
		rowFirst += n;
		const ContourPoint cp = silhouettePoint(pos.data(), nrm.data(), seen);
		const Point &a = points_[contourPoints_[j][cp.first]];
		const Point &b = points_[contourPoints_[j][std::min(cp.first + 1, n - 1)]];
		Point &blend = points_[blendedFirst_ + j];
		const float t = cp.t, s = 1.0f - cp.t;
		blend.neutral = s * a.neutral + t * b.neutral;
		blend.expression = s * a.expression + t * b.expression;
		blend.identity = s * a.identity + t * b.identity;
		blend.base = s * a.base + t * b.base;
		active_[j] = blendedFirst_ + j;
	}
}

float FaceFitter::evaluate(const Landmarks &q, Landmarks *projected) noexcept
{
	shapePoints(expression_);
	float e = 0.0f;
	for (int l = 0; l < kNumLandmarks; ++l) {
		const Eigen::Vector3f p = rotation_ * shape_[l] + translation_;
		const float x = focal_ * p.x() / p.z() + cx_, y = focal_ * p.y() / p.z() + cy_;
		if (projected)
			(*projected)[l] = { x, y };
		e += weight_[l] * ((x - q[l].x) * (x - q[l].x) + (y - q[l].y) * (y - q[l].y));
	}
	return e;
}

float FaceFitter::poseStep(const Landmarks &q) noexcept
{
	shapePoints(expression_);
	for (int it = 0; it < settings_.poseIterations; ++it) {
		Eigen::Matrix<float, 6, 6> h = Eigen::Matrix<float, 6, 6>::Zero();
		Eigen::Matrix<float, 6, 1> g = Eigen::Matrix<float, 6, 1>::Zero();
		for (int l = 0; l < kNumLandmarks; ++l) {
			const Eigen::Vector3f rs = rotation_ * shape_[l];
			const Eigen::Vector3f p = rs + translation_;
			if (p.z() <= 1.0f)
				return 1e30f;
			const Eigen::Vector2f r(q[l].x - (focal_ * p.x() / p.z() + cx_), q[l].y - (focal_ * p.y() / p.z() + cy_));
			const Eigen::Matrix<float, 2, 3> a = projectionJacobian(p, focal_);
			Eigen::Matrix<float, 2, 6> j;
			j.leftCols<3>() = -a * skew(rs); // d/dω of exp([ω]×)·R·S
			j.rightCols<3>() = a;
			h.noalias() += weight_[l] * j.transpose() * j;
			g.noalias() += weight_[l] * j.transpose() * r;
		}
		h.diagonal() *= 1.0f + 1e-4f;
		const Eigen::Matrix<float, 6, 1> d = h.ldlt().solve(g);
		if (!d.allFinite())
			return 1e30f;
		const float angle = d.head<3>().norm();
		if (angle > 1e-9f)
			rotation_ = Eigen::AngleAxisf(std::min(angle, 0.5f), d.head<3>() / angle).toRotationMatrix() * rotation_;
		translation_ += d.tail<3>();
		if (angle < 1e-6f && d.tail<3>().norm() < 1e-4f)
			break;
	}
	return evaluate(q, nullptr);
}

void FaceFitter::expressionStep(const Landmarks &q) noexcept
{
	// One Gauss-Newton step of pose and expression together: the pose update (ω, δT) is free, the
	// expression box-constrained; the expression priors act on the new expression x.
	constexpr int kPose = 6, kAll = kPose + kNumExpressions;
	shapePoints(expression_);
	Eigen::Matrix<float, kAll, kAll> h = Eigen::Matrix<float, kAll, kAll>::Zero();
	Eigen::Matrix<float, kAll, 1> g = Eigen::Matrix<float, kAll, 1>::Zero();
	for (int l = 0; l < kNumLandmarks; ++l) {
		const Eigen::Vector3f rs = rotation_ * shape_[l];
		const Eigen::Vector3f p = rs + translation_;
		const float w = weight_[l];
		const Eigen::Matrix<float, 2, 3> a = projectionJacobian(p, focal_);
		Eigen::Matrix<float, 2, kAll> j;
		j.leftCols<3>() = -a * skew(rs);
		j.middleCols<3>(3) = a;
		j.rightCols<kNumExpressions>().noalias() = (a * rotation_) * points_[active_[l]].expression;
		const Eigen::Vector2f r(q[l].x - (focal_ * p.x() / p.z() + cx_), q[l].y - (focal_ * p.y() / p.z() + cy_));
		h.noalias() += w * j.transpose() * j;
		g.noalias() += w * j.transpose() * r;
	}
	// In the unknowns z = (ω, δT, x) with x the new expression: r − J_v·(x − v) → g + H_·v·v.
	g.noalias() += h.rightCols<kNumExpressions>() * expression_;
	const float lv = settings_.expressionPrior * scale2_, lt = tracking_ ? settings_.temporalPrior * scale2_ : 0.0f;
	h.diagonal().tail<kNumExpressions>().array() += lv + lt;
	g.tail<kNumExpressions>() += lt * previous_;
	g.tail<kNumExpressions>() -= settings_.expressionSparsity * scale2_ * sparsityScale_; // λ₁·Σ c_j x_j, x ≥ 0
	h.diagonal().head<kPose>() *= 1.0f + 1e-3f;
	constexpr float kInf = std::numeric_limits<float>::infinity();
	Eigen::Matrix<float, kAll, 1> lo, hi, z;
	lo << Eigen::Matrix<float, kPose, 1>::Constant(-kInf), lo_;
	hi << Eigen::Matrix<float, kPose, 1>::Constant(kInf), hi_;
	z << Eigen::Matrix<float, kPose, 1>::Zero(), expression_;
	solveBoxQp<kAll>(h, g, lo, hi, z, settings_.expressionIterations);
	const Eigen::Vector3f w = z.head<3>();
	const float angle = w.norm();
	if (!z.allFinite())
		return;
	if (angle > 1e-9f)
		rotation_ = Eigen::AngleAxisf(std::min(angle, 0.5f), w / angle).toRotationMatrix() * rotation_;
	translation_ += z.segment<3>(3);
	expression_ = z.tail<kNumExpressions>();
}

void FaceFitter::identityStep(const Landmarks &q, bool commit) noexcept
{
	// One Gauss-Newton step of pose and identity together (both unconstrained), with the identity
	// evidence of the earlier first frames (identityH_, identityG_) and the prior λ_u‖u‖².
	constexpr int kPose = 6, kMax = kPose + kMaxIdentityModes;
	const int n = identityCount_;
	if (n == 0)
		return;
	shapePoints(expression_);
	Eigen::Matrix<float, kResiduals, kPose> jp;
	for (int l = 0; l < kNumLandmarks; ++l) {
		const Eigen::Vector3f rs = rotation_ * shape_[l];
		const Eigen::Vector3f p = rs + translation_;
		const float sw = std::sqrt(weight_[l]);
		const Eigen::Matrix<float, 2, 3> a = sw * projectionJacobian(p, focal_);
		jp.middleRows<2>(2 * l).leftCols<3>() = -a * skew(rs);
		jp.middleRows<2>(2 * l).rightCols<3>() = a;
		jacobianU_.middleRows<2>(2 * l).noalias() = (a * rotation_) * points_[active_[l]].identity;
		residual_(2 * l) = sw * (q[l].x - (focal_ * p.x() / p.z() + cx_));
		residual_(2 * l + 1) = sw * (q[l].y - (focal_ * p.y() / p.z() + cy_));
	}
	const auto ju = jacobianU_.leftCols(n);
	// Unknowns: the pose step and the new identity u (the residual is linear in u − u₀).
	const Eigen::Matrix<float, kResiduals, 1> target = residual_ + ju * identity_.head(n);
	if (commit) {
		identityH_.topLeftCorner(n, n).noalias() += ju.transpose() * ju;
		identityG_.head(n).noalias() += ju.transpose() * target;
		return;
	}
	using Square = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax>;
	using Column = Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMax, 1>;
	Square h(kPose + n, kPose + n);
	Column g(kPose + n);
	h.topLeftCorner<kPose, kPose>().noalias() = jp.transpose() * jp;
	h.topRightCorner(kPose, n).noalias() = jp.transpose() * ju;
	h.bottomLeftCorner(n, kPose) = h.topRightCorner(kPose, n).transpose();
	h.bottomRightCorner(n, n).noalias() = ju.transpose() * ju;
	h.bottomRightCorner(n, n) += identityH_.topLeftCorner(n, n);
	h.diagonal().tail(n).array() += settings_.identityPrior * scale2_;
	h.diagonal().head<kPose>() *= 1.0f + 1e-3f;
	g.head<kPose>().noalias() = jp.transpose() * target;
	g.tail(n).noalias() = ju.transpose() * target;
	g.tail(n) += identityG_.head(n);
	const Column z = h.ldlt().solve(g);
	if (!z.allFinite())
		return;
	const Eigen::Vector3f w = z.head<3>();
	const float angle = w.norm();
	if (angle > 1e-9f)
		rotation_ = Eigen::AngleAxisf(std::min(angle, 0.5f), w / angle).toRotationMatrix() * rotation_;
	translation_ += z.segment<3>(3);
	identity_.head(n) = z.tail(n);
	updateBases();
}

void FaceFitter::initialPose(const Landmarks &q) noexcept
{
	// Frontal, rolled like the eye line, at the distance that gives the eyes their size.
	const Point2f er = meanPoint(q, ibug::kRightEyeFirst, ibug::kRightEyeLast);
	const Point2f el = meanPoint(q, ibug::kLeftEyeFirst, ibug::kLeftEyeLast);
	Eigen::Vector3f mr = Eigen::Vector3f::Zero(), ml = Eigen::Vector3f::Zero();
	for (int i = ibug::kRightEyeFirst; i <= ibug::kRightEyeLast; ++i)
		mr += points_[i].base / 6.0f;
	for (int i = ibug::kLeftEyeFirst; i <= ibug::kLeftEyeLast; ++i)
		ml += points_[i].base / 6.0f;
	const float iodPx = std::hypot(el.x - er.x, el.y - er.y), iodCm = (ml - mr).norm();
	const float roll = std::atan2(el.y - er.y, el.x - er.x) * kDeg;
	rotation_ = rotationFromEuler(0.0f, 0.0f, -roll);
	const float z = focal_ * iodCm / std::max(iodPx, 1.0f);
	Point2f c;
	for (const Point2f &p : q)
		c.x += p.x / kNumLandmarks, c.y += p.y / kNumLandmarks;
	Eigen::Vector3f centre = Eigen::Vector3f::Zero();
	for (int l = 0; l < kNumLandmarks; ++l)
		centre += points_[l].base / kNumLandmarks;
	const Eigen::Vector3f rc = rotation_ * centre;
	translation_ = Eigen::Vector3f((c.x - cx_) * (z + rc.z()) / focal_ - rc.x(), (c.y - cy_) * (z + rc.z()) / focal_ - rc.y(), z);
	expression_.setZero();
	for (int l = 0; l < kNumLandmarks; ++l)
		active_[l] = l;
}

float FaceFitter::fitFrame(const Landmarks &q, bool withIdentity) noexcept
{
	if (!tracking_) {
		initialPose(q);
		poseStep(q);
	}
	for (int round = 0; round < settings_.rounds; ++round) {
		chooseContour();
		poseStep(q);
		if (withIdentity)
			identityStep(q, false);
		expressionStep(q);
	}
	chooseContour();
	return evaluate(q, nullptr);
}

float FaceFitter::estimateFocal(const Landmarks &q, std::array<double, kFocalCandidates> &errors) noexcept
{
	// Every candidate focal length from this frame's solution (identity as it stands); the one best
	// over all first frames plus a prior towards a common webcam's field of view wins.
	const Eigen::Matrix3f r0 = rotation_;
	const Eigen::Vector3f t0 = translation_;
	const ExpressionVector v0 = expression_;
	const float f0 = focal_;
	const bool tracking0 = tracking_;
	for (int k = 0; k < kFocalCandidates; ++k) {
		focal_ = focalCandidates_[k];
		translation_.z() = t0.z() * focal_ / f0;
		tracking_ = true;
		errors[k] = fitFrame(q, false);
		rotation_ = r0, translation_ = t0, expression_ = v0;
	}
	focal_ = f0;
	tracking_ = tracking0;
	std::array<double, kFocalCandidates> total {};
	const double priorF = settings_.focalPriorFraction * static_cast<double>(width_);
	for (int k = 0; k < kFocalCandidates; ++k) {
		const double d = std::log(focalCandidates_[k] / priorF);
		total[k] = focalError_[k] + errors[k] + (framesSeen_ / 3 + 1) * settings_.focalPrior * scale2_ * d * d;
	}
	int best = 0;
	for (int k = 1; k < kFocalCandidates; ++k)
		if (total[k] < total[best])
			best = k;
	// Parabola through the best candidate and its neighbours, in log focal length.
	float logF = std::log(focalCandidates_[best]);
	if (best > 0 && best < kFocalCandidates - 1) {
		const double a = total[best - 1], b = total[best], c = total[best + 1];
		const double den = a - 2.0 * b + c;
		const float step = std::log(focalCandidates_[1] / focalCandidates_[0]);
		if (den > 0.0)
			logF += step * static_cast<float>(std::clamp(0.5 * (a - c) / den, -0.5, 0.5));
	}
	return std::exp(logF);
}

void FaceFitter::setPerson(const IdentityVector &identity, float focalPx) noexcept
{
	identity_ = identity;
	identity_.tail(kMaxIdentityModes - identityCount_).setZero();
	if (focalPx > 0.0f)
		focal_ = focalPx;
	framesSeen_ = settings_.initFrames;
	updateBases(true);
}

bool FaceFitter::fit(const Landmarks &q, FitResult &out) noexcept
{
	const auto reject = [&] {
		out.valid = false;
		tracking_ = false;
		return false;
	};
	for (const Point2f &p : q)
		if (!std::isfinite(p.x) || !std::isfinite(p.y))
			return reject();
	const float iod = interOcularDistance(q);
	if (iod < 4.0f)
		return reject();
	scale2_ = (iod / 100.0f) * (iod / 100.0f);

	// While calibrating, a frame that turns out not to be a face must leave no trace.
	const bool calibrating = !calibrated();
	for (int l = 0; l <= ibug::kJawLast; ++l) // the jaw's weight: less while the person is learnt
		weight_[l] = calibrating ? settings_.calibrationContourWeight : settings_.contourWeight;
	const IdentityVector identityBefore = identity_;
	const float focalBefore = focal_;
	fitFrame(q, calibrating);
	std::array<double, kFocalCandidates> focalErrors {};
	// The focal length is scored on every third calibration frame: ten frames of evidence in the
	// first second, at a third of the cost.
	const bool scoreFocal = calibrating && settings_.focalPx <= 0.0f && framesSeen_ % 3 == 0;
	if (scoreFocal) {
		const float f = estimateFocal(q, focalErrors);
		translation_.z() *= f / focal_;
		focal_ = f;
		tracking_ = true;
		fitFrame(q, true);
	}

	evaluate(q, &out.projected);
	float sum = 0.0f;
	for (int l = 0; l < kNumLandmarks; ++l) {
		sum += std::hypot(out.projected[l].x - q[l].x, out.projected[l].y - q[l].y);
	}
	out.meanErrorPx = sum / kNumLandmarks;
	// A fit that cannot explain the landmarks to a tenth of the eye distance is not a face: start over.
	out.valid = out.meanErrorPx < 0.1f * iod && translation_.z() > 0.0f;
	if (!out.valid) {
		if (calibrating) {
			identity_ = identityBefore;
			focal_ = focalBefore;
			updateBases(true);
		}
		return reject();
	}
	if (calibrating) {
		identityStep(q, true);
		for (int k = 0; k < kFocalCandidates; ++k)
			focalError_[k] += focalErrors[k];
		updateBases(true);
		sampleNeutral(q);
		++framesSeen_;
	}
	out.calibrated = calibrated();
	previous_ = expression_;
	tracking_ = true;
	out.rotation = rotation_;
	out.translation = translation_;
	out.focalPx = focal_;
	out.expression = expression_;
	eulerDegrees(rotation_, out.yawDeg, out.pitchDeg, out.rollDeg);
	return true;
}

} // namespace moodcam::fit
