// The person's own face at the landmarks spread over the mesh: exact at each landmark, along the
// surface (the lips do not pull each other), gone away from the landmarks.
#include "core/fit/landmark_spread.hpp"

#include "core/fit/posed_face.hpp"

#include "tests/support/shipped_face_model.hpp"

#include <gtest/gtest.h>

namespace moodcam::fit {
namespace {

const std::string &kFaceModel = test::kShippedFaceModel;

std::unique_ptr<FaceModel> loadModel() { return test::loadShippedFaceModel(); }

#define REQUIRE_MODEL(m)                                                                                                                   \
	if (!(m))                                                                                                                          \
	GTEST_SKIP() << "needs " << kFaceModel << " (native build)"

std::vector<Eigen::Vector3f> spread(const LandmarkSpread &s, const LandmarkOffsets &o, int vertices)
{
	std::vector<Eigen::Vector3f> out(static_cast<std::size_t>(vertices), Eigen::Vector3f::Zero());
	s.add(o, out);
	return out;
}

TEST(LandmarkSpread, EachInnerLipLandmarksVertexTakesItsOwnOffsetAndFarVerticesNone)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	LandmarkSpread s;
	ASSERT_TRUE(s.configure(*model).isOk());
	LandmarkOffsets o {};
	for (int l = 0; l < kNumLandmarks; ++l)
		o[static_cast<std::size_t>(l)] = Eigen::Vector3f(0.01f * static_cast<float>(l), -0.2f, 0.05f);
	const auto out = spread(s, o, model->vertexCount);
	for (int l = LandmarkSpread::kFirst; l <= LandmarkSpread::kLast; ++l) {
		const Eigen::Vector3f &at = out[static_cast<std::size_t>(model->landmarkVertices[l])];
		EXPECT_LT((at - o[static_cast<std::size_t>(l)]).norm(), 1e-5f) << "landmark " << l;
	}
	// Far from the inner lips (the eyes, the brows, the jaw): nothing.
	int far = 0;
	for (int v = 0; v < model->vertexCount; ++v) {
		float nearest = 1e9f;
		for (int l = LandmarkSpread::kFirst; l <= LandmarkSpread::kLast; ++l)
			nearest = std::min(nearest, (model->neutral[static_cast<std::size_t>(v)] -
						     model->neutral[static_cast<std::size_t>(model->landmarkVertices[l])])
							    .norm());
		if (nearest > 2.5f) {
			++far;
			EXPECT_EQ(out[static_cast<std::size_t>(v)], Eigen::Vector3f::Zero()) << "vertex " << v;
		}
	}
	EXPECT_GT(far, model->vertexCount / 2);
	for (int l : { 8, 36, 45 }) // chin, eye corners
		EXPECT_EQ(out[static_cast<std::size_t>(model->landmarkVertices[l])], Eigen::Vector3f::Zero()) << "landmark " << l;
	EXPECT_FALSE(s.configure(*model, 2.0f, 1.0f).isOk()) << "a reach below the full weight's distance";
}

TEST(LandmarkSpread, TheLipsFollowTheirOwnLandmarksNotTheOtherLips)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	LandmarkSpread s;
	ASSERT_TRUE(s.configure(*model).isOk());
	// The camera saw the lips 0.4 cm apart where the model closes them: upper lip up, lower down.
	LandmarkOffsets o {};
	for (int l : { 61, 62, 63 })
		o[static_cast<std::size_t>(l)] = Eigen::Vector3f(0.0f, 0.2f, 0.0f);
	for (int l : { 65, 66, 67 })
		o[static_cast<std::size_t>(l)] = Eigen::Vector3f(0.0f, -0.2f, 0.0f);
	const auto out = spread(s, o, model->vertexCount);
	// Every vertex of the upper lip near its middle moves up, and of the lower down, though at rest
	// the two inner lips lie a hair apart.
	const Eigen::Vector3f upperInner = model->neutral[static_cast<std::size_t>(model->landmarkVertices[62])];
	const Eigen::Vector3f lowerInner = model->neutral[static_cast<std::size_t>(model->landmarkVertices[66])];
	ASSERT_LT((upperInner - lowerInner).norm(), 0.5f) << "the model's mouth is closed at rest";
	int upper = 0, lower = 0;
	for (int v = 0; v < model->vertexCount; ++v) {
		const Eigen::Vector3f &p = model->neutral[static_cast<std::size_t>(v)];
		const float upperDistance = (p - upperInner).norm(), lowerDistance = (p - lowerInner).norm();
		if (std::abs(p.x() - upperInner.x()) > 0.3f || std::min(upperDistance, lowerDistance) > 0.3f)
			continue;
		// Near the middle of the lips: the vertex on the upper lip's side of the mouth goes up.
		if (p.y() > upperInner.y() + 0.05f) {
			++upper;
			EXPECT_GT(out[static_cast<std::size_t>(v)].y(), 0.0f) << "upper-lip vertex " << v;
		}
		if (p.y() < lowerInner.y() - 0.05f) {
			++lower;
			EXPECT_LT(out[static_cast<std::size_t>(v)].y(), 0.0f) << "lower-lip vertex " << v;
		}
	}
	EXPECT_GE(upper, 3);
	EXPECT_GE(lower, 3);
}

TEST(LandmarkSpread, APosedFaceWithTheNeutralPutsItsLandmarksOnThePersonsFace)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	PosedFace posed, plain;
	ASSERT_TRUE(posed.configure(*model).isOk());
	ASSERT_TRUE(plain.configure(*model).isOk());
	FitResult pose;
	pose.rotation = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal();
	pose.translation = Eigen::Vector3f(0.0f, 0.0f, 60.0f);
	pose.focalPx = 700.0f;
	LandmarkOffsets o {};
	o[62] = Eigen::Vector3f(0.1f, 0.3f, 0.0f); // the upper lip's middle, up and to the side
	const ExpressionVector v = ExpressionVector::Zero();
	posed.pose(IdentityVector::Zero(), v, pose, &o);
	plain.pose(IdentityVector::Zero(), v, pose);
	const auto at = static_cast<std::size_t>(model->landmarkVertices[62]);
	EXPECT_LT((posed.positions()[at] - plain.positions()[at] - pose.rotation * o[62]).norm(), 1e-4f);
	const auto eye = static_cast<std::size_t>(model->landmarkVertices[36]);
	EXPECT_LT((posed.positions()[eye] - plain.positions()[eye]).norm(), 1e-6f) << "an eye's corner, far from the lips";
}

} // namespace
} // namespace moodcam::fit
