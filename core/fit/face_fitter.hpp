// Per-frame fit of the 3D face model to the 68 landmarks: pose, focal length, identity, expression.
//
// Camera model (paper Eq. 1 with a pinhole): a model point S (cm, +y up, +z out of the face) lands at
// P = R·S + T in camera space (x right, y down, z forward) and at p = f·(Px/Pz, Py/Pz) + (cx, cy) in
// the image. R includes the flip diag(1, −1, −1) that turns a frontal face towards the camera.
// Energy per frame, minimised by block coordinate descent (pose; then pose + identity while
// calibrating; then pose + expression as one box-constrained Gauss-Newton step):
//   E = Σ_l w_l ‖p_l(R, T, u, v) − q_l‖² + λ_v‖v‖² + λ₁Σc_j v_j + λ_t‖v − v_prev‖² + λ_u‖u‖²,  0 ≤ v ≤ 1,
// q_l the detected landmarks [68×2 px], u [n] identity in standard deviations, v [53] expression.
// The jaw landmarks 0..16 sit on the silhouette of their contour row for the current pose, identity
// and expression.
#pragma once

#include "core/face/face_types.hpp"
#include "core/fit/face_model.hpp"
#include "core/fit/landmark_spread.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace moodcam::fit {

using ExpressionVector = Eigen::Matrix<float, kNumExpressions, 1>;
using IdentityVector = Eigen::Matrix<float, kMaxIdentityModes, 1>;

struct FitSettings {
	int initFrames = 30; // identity and focal length are estimated over these frames (1 s), then frozen
	int rounds = 3; // block coordinate descent rounds per frame
	int poseIterations = 5; // Gauss-Newton steps of the pose per round
	int expressionIterations = 10; // projected Newton steps of the box-constrained expression per round
	float focalPx = 0.0f; // > 0: a known focal length; 0: estimated over the first frames
	// Prior of the estimate: focal length = this fraction of the frame width (≈ 60° across, a
	// typical webcam), weight in px² per frame per (ln f)².
	float focalPriorFraction = 0.85f;
	float focalPrior = 150.0f;
	// Priors, in px² per unit², for a face whose inter-ocular distance is 100 px (scaled with the face).
	float expressionPrior = 2.0f;
	// λ₁ of an L1 term λ₁·Σ c_j v_j (v ≥ 0): few shapes act at once. c_j is how far shape j moves
	// the landmark vertices (in 3D) against the average shape, so λ₁ is the price of the average shape.
	float expressionSparsity = 30.0f;
	float temporalPrior = 4.0f;
	// u ~ N(0, 1) against landmarks of σ px: the MAP weight is σ². 68-point detectors of this kind
	// are typically off by 3–5 % of the eye distance (3–5 px here), so 10. At 100 the identity
	// could not take its share and the pose and expression absorbed it (synthetic acceptance:
	// expression RMSE 0.080 → 0.076, worst angle 4.1° → 3.1°, mean reprojection 1.64 → 1.51 px).
	float identityPrior = 10.0f;
	float contourWeight = 0.5f; // jaw landmarks count less: their position along the jaw is vague
	// While the person is learnt, the jaw counts less still: the silhouette slides as the identity
	// changes, and at 0.5 it led the identity astray on turned heads (synthetic acceptance at 0.5 /
	// 0.1: 22 / 6 of 100 people with an angle over 2°, focal length 9.3 / 5.4 % off, expression
	// RMSE 0.075 / 0.072).
	float calibrationContourWeight = 0.1f;
	bool slidingContour = true;
	// Shapes held at zero: landmarks say nothing about gaze (eyeLook*).
	bool fitGaze = false;
	// The person's neutral: over the last `neutralFrames` frames of the calibration, what the
	// identity cannot explain of each landmark with the expression at rest (the median, so a word
	// spoken meanwhile does not count) becomes part of the person's face. A real face's own shape,
	// and where the landmark network draws its points (a jaw contour wider than the model's), are
	// otherwise taken for an expression: a neutral portrait fitted as cheekPuff 0.8–1.0. The user
	// is taken to be at rest in the first second; 0 turns it off.
	int neutralFrames = 15;
	// A smile held through those frames stays the user's expression: its part of the offsets (least
	// squares over the mouth's landmarks on mouthSmile_L/R, weights 0..1) is given back to the
	// expression. Without it a user who smiles as the box starts keeps that smile under every target:
	// the fit sees none, and the mapping has none to take out.
	bool keepHeldSmile = true;

	// For one still photo: the person is learnt from that frame alone and time is no object, so
	// more rounds and weaker priors (the identity prior at the 1 px² landmark noise level).
	static FitSettings photo() noexcept
	{
		FitSettings s;
		s.initFrames = 1;
		s.rounds = 20; // at 10 the contour had not settled (astronaut 2.02 % of the eye distance, 1.95 % at 20)
		s.identityPrior = 1.0f;
		s.expressionSparsity = 5.0f;
		s.calibrationContourWeight = s.contourWeight; // the one frame is the whole fit
		s.neutralFrames = 0; // a photo's expression is what it shows, not the person's neutral
		return s;
	}
};

struct FitResult {
	bool valid = false;
	Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity(); // model → camera, includes the flip
	Eigen::Vector3f translation = Eigen::Vector3f::Zero(); // cm
	float focalPx = 0.0f;
	float yawDeg = 0.0f, pitchDeg = 0.0f, rollDeg = 0.0f; // head rotation, frontal = 0
	ExpressionVector expression = ExpressionVector::Zero();
	Landmarks projected {}; // the fitted landmarks, px
	float meanErrorPx = 0.0f; // mean distance between projected and detected landmarks
	bool calibrated = false; // identity and focal frozen
};

// Head rotation from the model→camera rotation: R = F·Rz(roll)·Ry(yaw)·Rx(pitch), F = diag(1,−1,−1).
void eulerDegrees(const Eigen::Matrix3f &rotation, float &yawDeg, float &pitchDeg, float &rollDeg) noexcept;
Eigen::Matrix3f rotationFromEuler(float yawDeg, float pitchDeg, float rollDeg) noexcept;

// Silhouette rule for a jaw landmark: where along its row of candidates (front to side) the surface
// turns from facing the camera to facing away, i.e. n·P/|P| crosses zero. The point lies between
// candidate `first` and `first + 1`: (1 − t)·P[first] + t·P[first + 1]. positions/normals in
// camera space, one per candidate; count ≥ 1. A row facing the camera throughout gives its last
// candidate, one facing away throughout its first.
struct ContourPoint {
	int first = 0;
	float t = 0.0f;
};
ContourPoint silhouettePoint(const Eigen::Vector3f *positions, const Eigen::Vector3f *normals, int count) noexcept;

class FaceFitter
{
public:
	// Precomputes the landmark and contour bases; may allocate. The model must outlive the fitter.
	[[nodiscard]] Status configure(const FaceModel &model, const FitSettings &settings, int width, int height);
	// Forgets the person: identity and focal length are estimated again.
	void reset() noexcept;
	// Fits one frame's landmarks (px). No heap. false when the fit does not converge to a face.
	bool fit(const Landmarks &landmarks, FitResult &out) noexcept;

	// A person already known (identity, and focal length if > 0): no calibration frames.
	void setPerson(const IdentityVector &identity, float focalPx) noexcept;
	const IdentityVector &identity() const noexcept { return identity_; }
	// The person's neutral learnt in calibration (zero before, and with neutralFrames 0).
	const LandmarkOffsets &neutralOffsets() const noexcept { return neutralOffset_; }
	int identityCount() const noexcept { return identityCount_; }
	bool calibrated() const noexcept { return framesSeen_ >= settings_.initFrames; }
	float focalPx() const noexcept { return focal_; }
	int width() const noexcept { return width_; }
	int height() const noexcept { return height_; }

private:
	using Basis3xE = Eigen::Matrix<float, 3, kNumExpressions>;
	using Basis3xI = Eigen::Matrix<float, 3, kMaxIdentityModes>;
	static constexpr int kResiduals = 2 * kNumLandmarks;

	struct Point {
		Eigen::Vector3f neutral;
		Basis3xE expression;
		Basis3xI identity;
		Eigen::Vector3f base; // neutral + identity·u
	};

	void sampleNeutral(const Landmarks &q) noexcept; // one calibration frame's offsets, the median at the last
	void updateBases(bool ring = false) noexcept; // ring: also the vertices around the contour candidates (slower)
	void shapePoints(const ExpressionVector &v) noexcept; // shape_ of the active points
	void chooseContour() noexcept;
	float poseStep(const Landmarks &q) noexcept; // returns the weighted squared error
	void expressionStep(const Landmarks &q) noexcept;
	void identityStep(const Landmarks &q, bool commit) noexcept;
	float evaluate(const Landmarks &q, Landmarks *projected) noexcept; // weighted squared error
	void initialPose(const Landmarks &q) noexcept;
	float fitFrame(const Landmarks &q, bool withIdentity) noexcept;
	static constexpr int kFocalCandidates = 9;
	float estimateFocal(const Landmarks &q, std::array<double, kFocalCandidates> &errors) noexcept;

	FitSettings settings_;
	const FaceModel *model_ = nullptr; // outlives the fitter (the stage owns both)
	// The silhouette is that of the face as it is now: the normals of the contour candidates come
	// from the vertices around them, deformed by this person's identity and this frame's expression.
	// 1,249 of them, 0.8 MB: the expression deltas are copied next to each vertex because reading
	// them from the model, shape by shape, made a tracked frame slower (0.63 → 0.72 ms, 0.76 → 1.0).
	struct RingVertex {
		int vertex = 0;
		Eigen::Vector3f base; // neutral + identity·u
		Basis3xE expression;
	};
	std::vector<RingVertex> ring_;
	std::vector<Eigen::Vector3f> ringShape_; // scratch: the ring vertices with this frame's expression
	std::vector<unsigned> ringShapeStamp_; // ringShape_[i] is current when its stamp is ringStamp_
	unsigned ringStamp_ = 0;
	// Triangles around contour candidate k (as ring indices): [ringTriangleStart_[k], [k + 1]).
	std::vector<int> ringTriangleStart_;
	std::vector<std::array<int, 3>> ringTriangles_;
	int width_ = 0, height_ = 0, identityCount_ = 0;
	std::vector<Point> points_; // 68 landmark vertices, the contour rows, then 17 blended contour points
	std::array<std::array<int, kMaxContourCandidates>, kNumContourLandmarks> contourPoints_ {};
	std::array<int, kNumContourLandmarks> contourCount_ {};
	std::array<int, kNumLandmarks> active_ {}; // index into points_ for each landmark
	int blendedFirst_ = 0; // index in points_ of the blended contour point of jaw landmark 0
	std::array<float, kNumLandmarks> weight_ {};
	ExpressionVector sparsityScale_ = ExpressionVector::Ones();
	ExpressionVector lo_ = ExpressionVector::Zero(), hi_ = ExpressionVector::Ones(); // box; gaze held at 0

	// State carried between frames.
	Eigen::Matrix3f rotation_ = Eigen::Matrix3f::Identity();
	Eigen::Vector3f translation_ = Eigen::Vector3f::Zero();
	float focal_ = 0.0f, cx_ = 0.0f, cy_ = 0.0f;
	ExpressionVector expression_ = ExpressionVector::Zero();
	ExpressionVector previous_ = ExpressionVector::Zero();
	IdentityVector identity_ = IdentityVector::Zero();
	bool tracking_ = false;
	int framesSeen_ = 0;
	float scale2_ = 1.0f; // (inter-ocular px / 100)², scales the priors with the face

	// The person's neutral: per landmark, an offset (model space, cm) added to the landmark's point,
	// and the samples of it over the calibration's last frames.
	static constexpr int kMaxNeutralFrames = 30;
	LandmarkOffsets neutralOffset_ {};
	std::array<std::array<Eigen::Vector3f, kMaxNeutralFrames>, kNumLandmarks> neutralSamples_ {};
	int neutralSampleCount_ = 0;
	std::array<int, 2> smileShapes_ { -1, -1 }; // mouthSmile_L, mouthSmile_R in the model, -1 if it has none
	void keepSmile() noexcept; // the held smile's part of neutralOffset_ back to expression_

	// Identity normal equations accumulated over the first frames.
	Eigen::Matrix<float, kMaxIdentityModes, kMaxIdentityModes> identityH_;
	Eigen::Matrix<float, kMaxIdentityModes, 1> identityG_;
	// Focal length candidates and their accumulated errors over the first frames.
	std::array<float, kFocalCandidates> focalCandidates_ {};
	std::array<double, kFocalCandidates> focalError_ {};

	// Scratch (members, so fit() allocates nothing).
	std::array<Eigen::Vector3f, kNumLandmarks> shape_ {};
	Eigen::Matrix<float, kResiduals, kMaxIdentityModes> jacobianU_;
	Eigen::Matrix<float, kResiduals, 1> residual_;
};

} // namespace moodcam::fit
