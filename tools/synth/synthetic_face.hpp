// Synthetic faces with known truth: the face model posed, deformed and projected to 68 landmarks.
//
// Used by the fitting tests and benchmarks: a random person (identity ~ N(0, 1) per mode), a
// performance that moves smoothly between random keyframes of pose and expression, and the
// landmarks a perfect detector would report (jaw points on the silhouette), plus pixel noise.
#pragma once

#include "core/fit/face_fitter.hpp"
#include "core/fit/face_model.hpp"

#include <random>
#include <vector>

namespace moodcam::synth {

struct FacePose {
	float yawDeg = 0.0f, pitchDeg = 0.0f, rollDeg = 0.0f;
	Eigen::Vector3f translation { 0.0f, 0.0f, 50.0f }; // cm, camera space
};

struct SyntheticFrame {
	FacePose pose;
	fit::ExpressionVector expression = fit::ExpressionVector::Zero();
	Landmarks landmarks {}; // with noise
	Landmarks exact {}; // without
};

struct PerformanceSettings {
	int width = 640, height = 480;
	float focalPx = 600.0f;
	float maxYawDeg = 30.0f, maxPitchDeg = 20.0f, maxRollDeg = 15.0f;
	float noisePx = 1.0f; // standard deviation per coordinate
	int maxActiveShapes = 3; // 1..this many non-gaze shapes per keyframe, each 0.2..1
	float eyeDistancePx[2] = { 90.0f, 130.0f };
};

class FaceSynth
{
public:
	explicit FaceSynth(const fit::FaceModel &model, unsigned seed = 1);

	// A new person: identity coefficients drawn from N(0, 1).
	void newPerson();
	void setIdentity(std::span<const float> identity);
	const std::vector<float> &identity() const noexcept { return identity_; }
	// The same, as the fitter takes it (FaceFitter::setPerson): the modes beyond the model's are 0.
	fit::IdentityVector identityVector() const noexcept;

	// The landmarks of one pose and expression (jaw on the silhouette of the deformed mesh).
	Landmarks project(const FacePose &pose, const fit::ExpressionVector &expression, const PerformanceSettings &s);
	// frames frames moving (smoothstep) from one random keyframe to another.
	std::vector<SyntheticFrame> performance(int frames, const PerformanceSettings &s);

	fit::ExpressionVector randomExpression(int maxActiveShapes);
	FacePose randomPose(const PerformanceSettings &s);
	std::mt19937 &rng() noexcept { return rng_; }

private:
	const fit::FaceModel &model_;
	std::mt19937 rng_;
	std::vector<float> identity_;
	std::vector<Eigen::Vector3f> mesh_, normals_;
};

} // namespace moodcam::synth
