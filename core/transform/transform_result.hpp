// What the "transform" stage hands the compositor: the target expression of an earlier frame.
#pragma once

#include "core/base/expression.hpp"
#include "core/fit/face_fitter.hpp"

namespace moodcam::transform {

struct TransformResult {
	bool valid = false;
	int delayFrames = 0; // the values below belong to the frame this many frames before this one
	Expression target = Expression::Neutral; // what was asked for (mid-ramp: the new target)
	float ramp = 1.0f; // 0..1 of the way from the previous target to `target`
	float confidence = 0.0f; // the target discriminator's belief in v*, 0..1
	fit::ExpressionVector source = fit::ExpressionVector::Zero(); // tracked v of that frame
	fit::ExpressionVector expression = fit::ExpressionVector::Zero(); // v*
	// That frame's camera and pose (model → camera), for the re-render.
	Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
	Eigen::Vector3f translation = Eigen::Vector3f::Zero();
	float focalPx = 0.0f;
};

} // namespace moodcam::transform
