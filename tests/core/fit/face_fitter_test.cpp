// The face fit against synthesis: random people, poses and expressions with known truth.
#include "core/fit/face_fitter.hpp"

#include "tests/support/alloc_counter.hpp"
#include "tools/synth/synthetic_face.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace moodcam::fit {
namespace {

const std::string kFaceModel = std::string(MOODCAM_MODEL_DIR) + "/face_model.mcm";

class FaceFitterTest : public ::testing::Test
{
protected:
	static void SetUpTestSuite()
	{
		if (!std::filesystem::exists(kFaceModel))
			return;
		auto file = nn::ModelFile::readFile(kFaceModel);
		auto model = file ? FaceModel::load(*file) : Result<FaceModel>(file.status());
		if (model)
			model_ = new FaceModel(std::move(*model));
	}
	static void TearDownTestSuite()
	{
		delete model_;
		model_ = nullptr;
	}
	void SetUp() override
	{
		if (!model_)
			GTEST_SKIP() << kFaceModel << " not built (the native build imports it)";
	}
	static FaceModel *model_;
};

FaceModel *FaceFitterTest::model_ = nullptr;

TEST(FaceFitEuler, RoundTripsAndNamesTheAxes)
{
	for (float yaw : { -30.0f, 0.0f, 25.0f })
		for (float pitch : { -20.0f, 10.0f })
			for (float roll : { -15.0f, 5.0f }) {
				float y, p, r;
				eulerDegrees(rotationFromEuler(yaw, pitch, roll), y, p, r);
				EXPECT_NEAR(y, yaw, 1e-3f);
				EXPECT_NEAR(p, pitch, 1e-3f);
				EXPECT_NEAR(r, roll, 1e-3f);
			}
	// Frontal: the face's +z (out of the face) points back at the camera (−z).
	EXPECT_NEAR((rotationFromEuler(0, 0, 0) * Eigen::Vector3f::UnitZ()).z(), -1.0f, 1e-6f);
	// Yaw turns the face's +z towards the camera's +x or −x, pitch towards ±y.
	EXPECT_GT(std::fabs((rotationFromEuler(30, 0, 0) * Eigen::Vector3f::UnitZ()).x()), 0.4f);
	EXPECT_GT(std::fabs((rotationFromEuler(0, 20, 0) * Eigen::Vector3f::UnitZ()).y()), 0.3f);
}

TEST(FaceFitSilhouette, FindsWhereTheSurfaceTurnsAway)
{
	// A row along a cylinder seen from the front: normals rotate from facing the camera to away.
	std::array<Eigen::Vector3f, 5> pos, nrm;
	for (int k = 0; k < 5; ++k) {
		const float a = -0.6f + 0.3f * k; // 0.0 rad is perpendicular to the ray (at k = 2)
		pos[k] = Eigen::Vector3f(0.0f, 0.0f, 50.0f);
		nrm[k] = Eigen::Vector3f(std::cos(a), 0.0f, std::sin(a));
	}
	const ContourPoint cp = silhouettePoint(pos.data(), nrm.data(), 5);
	EXPECT_EQ(cp.first, 1);
	EXPECT_NEAR(cp.t, 1.0f, 1e-5f);
	nrm[2] = Eigen::Vector3f(std::cos(-0.1f), 0.0f, std::sin(-0.1f)); // crossing moves to between 2 and 3
	const ContourPoint c2 = silhouettePoint(pos.data(), nrm.data(), 5);
	EXPECT_EQ(c2.first, 2);
	EXPECT_GT(c2.t, 0.1f);
	EXPECT_LT(c2.t, 0.6f);
	for (auto &n : nrm)
		n = -Eigen::Vector3f::UnitZ(); // all facing the camera: the last candidate
	EXPECT_EQ(silhouettePoint(pos.data(), nrm.data(), 5).first, 4);
}

TEST_F(FaceFitterTest, KnownPersonAndCameraExactLandmarks)
{
	// Without noise and with the identity and focal length known, what is left is the model's own
	// ambiguity (distinct expressions that give the same landmarks): pose within a degree or so.
	synth::PerformanceSettings ps;
	ps.noisePx = 0.0f;
	FitSettings fs;
	synth::FaceSynth synth(*model_, 9);
	FaceFitter fitter;
	ASSERT_TRUE(fitter.configure(*model_, fs, ps.width, ps.height));
	float worst = 0.0f;
	double reprojection = 0.0, expressionSq = 0.0;
	int weights = 0;
	for (int c = 0; c < 20; ++c) {
		fitter.reset();
		synth.newPerson();
		fitter.setPerson(synth.identityVector(), ps.focalPx);
		for (const auto &f : synth.performance(10, ps)) {
			FitResult r;
			ASSERT_TRUE(fitter.fit(f.landmarks, r));
			worst = std::max({ worst, std::fabs(r.yawDeg - f.pose.yawDeg), std::fabs(r.pitchDeg - f.pose.pitchDeg),
					   std::fabs(r.rollDeg - f.pose.rollDeg) });
			reprojection += r.meanErrorPx / 200.0;
			for (int j = 0; j < kNumExpressions; ++j)
				if (model_->expressionNames[j].rfind("eyeLook", 0) != 0) {
					expressionSq += std::pow(r.expression(j) - f.expression(j), 2.0);
					++weights;
				}
		}
	}
	const double rmse = std::sqrt(expressionSq / weights);
	std::printf("known person, exact landmarks: worst angle %.2f°, reprojection %.3f px, expression RMSE %.4f\n", worst, reprojection,
		    rmse);
	// What is left is ambiguity: other weights that give the same landmarks, not noise. At one L1
	// price for every shape (λ₁ 20) it was 0.053: the shapes that barely move the landmarks stayed at 0.
	EXPECT_LE(rmse, 0.048);
	EXPECT_LE(worst, 1.5f);
	EXPECT_LE(reprojection, 0.5);
}

TEST_F(FaceFitterTest, TheJawLandmarksSitOnTheSilhouetteOfTheOpenMouth)
{
	// An open jaw turns the chin's normals: the silhouette is that of the face as it is, not of the
	// person's neutral face. Person and camera known, exact landmarks, head turned 25°.
	synth::PerformanceSettings ps;
	synth::FaceSynth synth(*model_, 5);
	FitSettings fs;
	FaceFitter fitter;
	ASSERT_TRUE(fitter.configure(*model_, fs, ps.width, ps.height));
	ExpressionVector v = ExpressionVector::Zero();
	v(model_->expressionIndex("jawOpen")) = 0.9f;
	double worstJaw = 0.0, meanJaw = 0.0;
	for (int c = 0; c < 8; ++c) {
		synth.newPerson();
		fitter.reset();
		fitter.setPerson(synth.identityVector(), ps.focalPx);
		synth::FacePose pose;
		pose.yawDeg = c % 2 ? 25.0f : -25.0f;
		pose.pitchDeg = c < 4 ? 10.0f : -10.0f;
		const Landmarks q = synth.project(pose, v, ps);
		FitResult r;
		for (int f = 0; f < 5; ++f)
			ASSERT_TRUE(fitter.fit(q, r));
		double jaw = 0.0;
		for (int l = 0; l < kNumContourLandmarks; ++l)
			jaw += std::hypot(r.projected[l].x - q[l].x, r.projected[l].y - q[l].y) / kNumContourLandmarks;
		worstJaw = std::max(worstJaw, jaw);
		meanJaw += jaw / 8.0;
		EXPECT_GT(r.expression(model_->expressionIndex("jawOpen")), 0.7f) << "person " << c;
	}
	std::printf("open jaw, turned head: jaw landmarks off by %.3f px on average, %.3f px for the worst person\n", meanJaw, worstJaw);
	// With the neutral face's normals: 1.93 px on average, 4.31 px for the worst person.
	EXPECT_LT(meanJaw, 0.5);
	EXPECT_LT(worstJaw, 1.5);
}

TEST_F(FaceFitterTest, ASidewaysJawOnATurnedHeadIsNotTakenForAForwardOne)
{
	// Turned away, a jaw pushed sideways and one pushed forward move the chin alike on the image.
	// The L1 price of a shape is how far it moves the landmark vertices in 3D: priced by what a
	// frontal view sees, jawForward was the cheap stand-in (4 of these 8 people: sideways 0, forward
	// up to 0.47). Person and camera known, exact landmarks.
	synth::PerformanceSettings ps;
	synth::FaceSynth synth(*model_, 7);
	FitSettings fs;
	FaceFitter fitter;
	ASSERT_TRUE(fitter.configure(*model_, fs, ps.width, ps.height));
	const int forward = model_->expressionIndex("jawForward");
	float worstSideways = 1.0f, worstForward = 0.0f;
	for (int c = 0; c < 8; ++c) {
		synth.newPerson();
		fitter.reset();
		fitter.setPerson(synth.identityVector(), ps.focalPx);
		const int sideways = model_->expressionIndex(c % 2 ? "jawLeft" : "jawRight");
		ExpressionVector v = ExpressionVector::Zero();
		v(sideways) = 0.6f;
		synth::FacePose pose;
		pose.yawDeg = c < 4 ? 30.0f : -30.0f;
		pose.pitchDeg = (c / 2) % 2 ? 10.0f : -10.0f;
		// The jaw moves aside over 10 frames and is held for 10, as in a video.
		FitResult r;
		for (int f = 0; f < 20; ++f)
			ASSERT_TRUE(fitter.fit(synth.project(pose, v * std::min(1.0f, f / 10.0f), ps), r));
		worstSideways = std::min(worstSideways, r.expression(sideways));
		worstForward = std::max(worstForward, r.expression(forward));
		EXPECT_NEAR(r.expression(sideways), 0.6f, 0.15f) << "person " << c << ", " << model_->expressionNames[sideways];
		EXPECT_LT(r.expression(forward), 0.1f) << "person " << c;
	}
	std::printf("sideways jaw 0.6, head turned 30°: fitted %.3f at the least, jawForward %.3f at the most\n", worstSideways,
		    worstForward);
}

TEST_F(FaceFitterTest, FitAllocatesNothingAfterConfigure)
{
	synth::PerformanceSettings ps;
	FitSettings fs;
	fs.initFrames = 5;
	synth::FaceSynth synth(*model_, 4);
	synth.newPerson();
	const auto frames = synth.performance(40, ps);
	FaceFitter fitter;
	ASSERT_TRUE(fitter.configure(*model_, fs, ps.width, ps.height));
	FitResult r;
	const long before = test::allocationCount();
	for (const auto &f : frames)
		fitter.fit(f.landmarks, r);
	EXPECT_EQ(test::allocationCount() - before, 0);
	EXPECT_TRUE(r.valid);
}

TEST_F(FaceFitterTest, RefusesWhatIsNotAFace)
{
	FaceFitter fitter;
	ASSERT_TRUE(fitter.configure(*model_, {}, 640, 480));
	FitResult r;
	Landmarks nan {};
	nan[10].x = std::numeric_limits<float>::quiet_NaN();
	EXPECT_FALSE(fitter.fit(nan, r));
	EXPECT_FALSE(r.valid);
	Landmarks dot {};
	for (auto &p : dot)
		p = { 320.0f, 240.0f }; // every landmark on one pixel
	EXPECT_FALSE(fitter.fit(dot, r));
	// Scrambled landmarks: eyes where the chin should be.
	synth::FaceSynth synth(*model_, 8);
	synth::PerformanceSettings ps;
	auto frames = synth.performance(1, ps);
	Landmarks scrambled = frames[0].landmarks;
	std::reverse(scrambled.begin(), scrambled.end());
	EXPECT_FALSE(fitter.fit(scrambled, r));
	// And a real face straight after is fitted.
	EXPECT_TRUE(fitter.fit(frames[0].landmarks, r));
	EXPECT_FALSE(fitter.configure(*model_, {}, 0, 480));
	FitSettings bad;
	bad.rounds = 0;
	EXPECT_FALSE(fitter.configure(*model_, bad, 640, 480));
}

} // namespace
} // namespace moodcam::fit

namespace moodcam::fit {
namespace {

// The largest fitted weight over frames 30..59 of a still, neutral face whose landmarks are drawn
// wider at the cheeks and higher at the brows than the model's (as face-api's network draws a real
// face), then the smile fitted when the same face smiles after the calibration.
struct NeutralRun {
	float largestAtRest = 0.0f;
	std::string largestShape;
	float smile = 0.0f;
};

NeutralRun runBiasedNeutral(const FaceModel &model, const FitSettings &fs, int smileFrom = 60)
{
	synth::PerformanceSettings ps;
	synth::FaceSynth synth(model, 5);
	synth.newPerson();
	synth::FacePose pose;
	pose.yawDeg = 6.0f, pose.pitchDeg = -4.0f;
	FaceFitter fitter;
	if (!fitter.configure(model, fs, ps.width, ps.height))
		return {};
	const int smileL = model.expressionIndex("mouthSmile_L"), smileR = model.expressionIndex("mouthSmile_R");
	std::mt19937 rng(3);
	std::normal_distribution<float> noise(0.0f, 0.5f);
	NeutralRun run;
	for (int f = 0; f < 90; ++f) {
		ExpressionVector v = ExpressionVector::Zero();
		if (f >= smileFrom)
			v(smileL) = v(smileR) = 0.6f;
		Landmarks q = synth.project(pose, v, ps);
		const float iod = std::hypot(q[45].x - q[36].x, q[45].y - q[36].y);
		Point2f centre;
		for (const Point2f &p : q)
			centre.x += p.x / kNumLandmarks, centre.y += p.y / kNumLandmarks;
		for (int l = 0; l < kNumLandmarks; ++l) {
			if (l >= 3 && l <= 13) // the lower contour 10 % of the eye distance further out
				q[l].x += 0.10f * iod * (q[l].x > centre.x ? 1.0f : -1.0f);
			if (l >= 17 && l <= 26) // the brows 3 % higher
				q[l].y -= 0.03f * iod;
			q[l].x += noise(rng), q[l].y += noise(rng);
		}
		FitResult r;
		if (!fitter.fit(q, r))
			return {};
		if (f >= 30 && f < 60)
			for (int j = 0; j < kNumExpressions; ++j) {
				const std::string &name = model.expressionNames[j];
				if (name.rfind("eyeLook", 0) == 0 || name.rfind("eyeBlink", 0) == 0 || r.expression(j) <= run.largestAtRest)
					continue;
				run.largestAtRest = r.expression(j), run.largestShape = name;
			}
		if (f == 89)
			run.smile = 0.5f * (r.expression(smileL) + r.expression(smileR));
	}
	return run;
}

TEST_F(FaceFitterTest, APersonsOwnShapeIsLearntAsTheirNeutral)
{
	FitSettings off;
	off.neutralFrames = 0;
	const NeutralRun without = runBiasedNeutral(*model_, off);
	const NeutralRun with = runBiasedNeutral(*model_, FitSettings {});
	std::printf("still neutral face, landmarks drawn wider: largest weight %.2f (%s) without the learnt neutral, %.2f (%s) "
		    "with; a later smile 0.6 fitted as %.2f / %.2f\n",
		    without.largestAtRest, without.largestShape.c_str(), with.largestAtRest, with.largestShape.c_str(), without.smile,
		    with.smile);
	EXPECT_GT(without.largestAtRest, 0.3f); // the convention alone reads as an expression
	EXPECT_LE(with.largestAtRest, 0.2f);
	EXPECT_GE(with.smile, 0.4f); // what the face does afterwards is still seen
}

TEST_F(FaceFitterTest, ASmileHeldFromTheFirstFrameStaysTheUsersExpression)
{
	FitSettings absorbed;
	absorbed.keepHeldSmile = false;
	const NeutralRun lost = runBiasedNeutral(*model_, absorbed, 0);
	const NeutralRun kept = runBiasedNeutral(*model_, FitSettings {}, 0);
	std::printf("smile 0.6 held from the first frame, after calibration: fitted as %.2f taken into the neutral, %.2f kept\n",
		    lost.smile, kept.smile);
	EXPECT_LE(lost.smile, 0.15f); // the learnt neutral alone takes the smile for the person's face
	// Part of it: the identity, learnt over the same frames, takes some of the smile as the face's
	// shape (0.25 of 0.6 when this was written).
	EXPECT_GE(kept.smile, 0.2f);
}

} // namespace
} // namespace moodcam::fit
