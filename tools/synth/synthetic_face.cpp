// Synthetic landmarks from the face model.
#include "tools/synth/synthetic_face.hpp"

#include <Eigen/Geometry>

#include <algorithm>

namespace moodcam::synth {

FaceSynth::FaceSynth(const fit::FaceModel &model, unsigned seed)
	: model_(model), rng_(seed), identity_(model.identityCount, 0.0f), mesh_(model.vertexCount), normals_(model.vertexCount)
{}

void FaceSynth::newPerson()
{
	std::normal_distribution<float> n01;
	for (float &u : identity_)
		u = n01(rng_);
}

void FaceSynth::setIdentity(std::span<const float> identity)
{
	std::fill(identity_.begin(), identity_.end(), 0.0f);
	std::copy_n(identity.begin(), std::min(identity.size(), identity_.size()), identity_.begin());
}

fit::IdentityVector FaceSynth::identityVector() const noexcept
{
	fit::IdentityVector u = fit::IdentityVector::Zero();
	for (std::size_t i = 0; i < identity_.size() && i < static_cast<std::size_t>(fit::kMaxIdentityModes); ++i)
		u(static_cast<int>(i)) = identity_[i];
	return u;
}

fit::ExpressionVector FaceSynth::randomExpression(int maxActiveShapes)
{
	std::uniform_real_distribution<float> u01;
	fit::ExpressionVector v = fit::ExpressionVector::Zero();
	const int active = 1 + std::min(maxActiveShapes - 1, static_cast<int>(u01(rng_) * maxActiveShapes));
	for (int k = 0; k < active; ++k) {
		int j;
		do
			j = std::min(fit::kNumExpressions - 1, static_cast<int>(u01(rng_) * fit::kNumExpressions));
		while (model_.expressionNames[j].rfind("eyeLook", 0) == 0);
		v(j) = 0.2f + 0.8f * u01(rng_);
	}
	return v;
}

FacePose FaceSynth::randomPose(const PerformanceSettings &s)
{
	std::uniform_real_distribution<float> u11(-1.0f, 1.0f);
	FacePose p;
	p.yawDeg = s.maxYawDeg * u11(rng_);
	p.pitchDeg = s.maxPitchDeg * u11(rng_);
	p.rollDeg = s.maxRollDeg * u11(rng_);
	return p;
}

Landmarks FaceSynth::project(const FacePose &pose, const fit::ExpressionVector &expression, const PerformanceSettings &s)
{
	fit::deformMesh(model_, identity_, std::span<const float>(expression.data(), fit::kNumExpressions), mesh_);
	std::fill(normals_.begin(), normals_.end(), Eigen::Vector3f::Zero());
	for (const render::Triangle &t : model_.triangles) {
		const Eigen::Vector3f n = (mesh_[t[1]] - mesh_[t[0]]).cross(mesh_[t[2]] - mesh_[t[0]]);
		for (int i : t)
			normals_[i] += n;
	}
	const Eigen::Matrix3f r = fit::rotationFromEuler(pose.yawDeg, pose.pitchDeg, pose.rollDeg);
	const float cx = 0.5f * (s.width - 1), cy = 0.5f * (s.height - 1);
	Landmarks out;
	for (int l = 0; l < kNumLandmarks; ++l) {
		Eigen::Vector3f p = r * mesh_[model_.landmarkVertices[l]] + pose.translation;
		if (l < fit::kNumContourLandmarks) {
			std::array<Eigen::Vector3f, fit::kMaxContourCandidates> pos, nrm;
			int n = 0;
			for (int c : model_.contourCandidates[l])
				if (c >= 0) {
					pos[n] = r * mesh_[c] + pose.translation;
					nrm[n] = r * normals_[c].normalized();
					++n;
				}
			const fit::ContourPoint cp = fit::silhouettePoint(pos.data(), nrm.data(), n);
			p = (1.0f - cp.t) * pos[cp.first] + cp.t * pos[std::min(cp.first + 1, n - 1)];
		}
		out[l] = { s.focalPx * p.x() / p.z() + cx, s.focalPx * p.y() / p.z() + cy };
	}
	return out;
}

std::vector<SyntheticFrame> FaceSynth::performance(int frames, const PerformanceSettings &s)
{
	std::uniform_real_distribution<float> u01;
	std::normal_distribution<float> noise(0.0f, 1.0f);
	const fit::ExpressionVector va = randomExpression(s.maxActiveShapes), vb = randomExpression(s.maxActiveShapes);
	const FacePose pa = randomPose(s), pb = randomPose(s);
	const float iod = s.eyeDistancePx[0] + (s.eyeDistancePx[1] - s.eyeDistancePx[0]) * u01(rng_);
	const float z = s.focalPx * 8.9f / iod; // the model's eyes are ≈ 8.9 cm apart
	const Eigen::Vector3f t((u01(rng_) - 0.5f) * 0.3f * z, (u01(rng_) - 0.5f) * 0.2f * z, z);
	std::vector<SyntheticFrame> out(frames);
	for (int f = 0; f < frames; ++f) {
		float a = frames > 1 ? static_cast<float>(f) / (frames - 1) : 0.0f;
		a = a * a * (3.0f - 2.0f * a);
		SyntheticFrame &sf = out[f];
		sf.expression = (1.0f - a) * va + a * vb;
		sf.pose.yawDeg = (1.0f - a) * pa.yawDeg + a * pb.yawDeg;
		sf.pose.pitchDeg = (1.0f - a) * pa.pitchDeg + a * pb.pitchDeg;
		sf.pose.rollDeg = (1.0f - a) * pa.rollDeg + a * pb.rollDeg;
		sf.pose.translation = t;
		sf.exact = project(sf.pose, sf.expression, s);
		for (int l = 0; l < kNumLandmarks; ++l)
			sf.landmarks[l] = { sf.exact[l].x + s.noisePx * noise(rng_), sf.exact[l].y + s.noisePx * noise(rng_) };
	}
	return out;
}

} // namespace moodcam::synth
