// The int8 network against the float network on every face of the test photos (acceptance:
// mean error ≤ 1 % of the inter-ocular distance), every kernel path bit-exact on real faces,
// and the float network against OpenCV DNN running the same weights.
#include "core/face/face_crop.hpp"
#include "core/face/face_tracker.hpp"
#include "core/nn/landmark_net.hpp"
#include "tests/support/face_photos.hpp"
#include "tools/bench/opencv_landmark_net.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace moodcam {
namespace {

class LandmarkAccuracy : public ::testing::Test
{
protected:
	static void SetUpTestSuite()
	{
		skip_ = test::missingFaceAssets();
		if (!skip_.empty())
			return;
		auto m = nn::ModelFile::readFile(test::landmarkModelPath());
		ASSERT_TRUE(m) << m.status().message();
		model_ = new nn::ModelFile(std::move(*m));
		faces_ = new std::vector<test::PhotoFace>(test::detectPhotoFaces());
	}
	static void TearDownTestSuite()
	{
		delete model_;
		delete faces_;
	}
	void SetUp() override
	{
		if (!skip_.empty())
			GTEST_SKIP() << skip_;
	}

	// The square the tracker would use: detector framing refined once by the float network.
	static FaceSquare trackedSquare(nn::LandmarkNetF32 &f32, const test::PhotoFace &face, std::vector<float> &input)
	{
		const FaceSquare sq = squareFromDetection(face.box);
		sampleSquare(test::viewOf(face.image), sq, nn::kLandmarkInputSize, input.data());
		normaliseForLandmarks(input.data(), nn::kLandmarkInputValues, input.data());
		float out[nn::kLandmarkOutputs];
		f32.run(input.data(), out);
		Landmarks l;
		landmarksFromOutput(out, sq, l);
		return squareFromLandmarks(l);
	}

	static void inputFor(const test::PhotoFace &face, const FaceSquare &sq, std::vector<float> &input)
	{
		sampleSquare(test::viewOf(face.image), sq, nn::kLandmarkInputSize, input.data());
		normaliseForLandmarks(input.data(), nn::kLandmarkInputValues, input.data());
	}

	static inline std::string skip_;
	static inline nn::ModelFile *model_ = nullptr;
	static inline std::vector<test::PhotoFace> *faces_ = nullptr;
};

TEST_F(LandmarkAccuracy, FindsTheFacesOfTheTestPhotos)
{
	// astronaut: 1; the six demo photos hold 3–5 people each (some turned away).
	EXPECT_GE(faces_->size(), 10u);
	int astronaut = 0;
	for (const auto &f : *faces_)
		astronaut += f.photo.find("astronaut") != std::string::npos;
	EXPECT_EQ(astronaut, 1);
}

TEST_F(LandmarkAccuracy, Int8WithinOnePercentOfInterOcularDistance)
{
	auto f32 = nn::LandmarkNetF32::load(*model_);
	ASSERT_TRUE(f32) << f32.status().message();
	auto s8 = nn::LandmarkNetS8::load(*model_, nn::bestKernels());
	ASSERT_TRUE(s8) << s8.status().message();
	std::vector<float> input(nn::kLandmarkInputValues);
	// All detections (a few are not faces, or faces turned too far), and the faces the tracker
	// accepts (plausible float landmarks).
	double sum = 0.0, sumAccepted = 0.0, worstAccepted = 0.0;
	int accepted = 0;
	for (const auto &face : *faces_) {
		const FaceSquare sq = trackedSquare(*f32, face, input);
		inputFor(face, sq, input);
		float of[nn::kLandmarkOutputs], oi[nn::kLandmarkOutputs];
		f32->run(input.data(), of);
		(*s8)->setInput(input.data());
		(*s8)->run(oi);
		Landmarks lf, li;
		landmarksFromOutput(of, sq, lf);
		landmarksFromOutput(oi, sq, li);
		double err = 0.0;
		for (int i = 0; i < kNumLandmarks; ++i)
			err += std::hypot(lf[i].x - li[i].x, lf[i].y - li[i].y);
		err /= kNumLandmarks * interOcularDistance(lf);
		std::printf("  %s face at (%.0f, %.0f) %.0f px: %.3f %% of IOD, plausibility %.2f\n",
			    face.photo.substr(face.photo.rfind('/') + 1).c_str(), face.box.x, face.box.y, face.box.w, 100 * err,
			    landmarkPlausibility(lf, sq));
		sum += err;
		if (landmarkPlausibility(lf, sq) >= FaceTrackerSettings {}.minConfidence) {
			++accepted;
			sumAccepted += err;
			worstAccepted = std::max(worstAccepted, err);
		}
	}
	const double mean = sum / static_cast<double>(faces_->size()), meanAccepted = sumAccepted / std::max(1, accepted);
	std::printf("int8 vs float: all %zu detections mean %.3f %% of IOD; %d accepted faces mean %.3f %%, worst %.3f %%\n",
		    faces_->size(), 100 * mean, accepted, 100 * meanAccepted, 100 * worstAccepted);
	EXPECT_LE(mean, 0.01);
	EXPECT_GE(accepted, 10);
	EXPECT_LE(meanAccepted, 0.01);
	EXPECT_LE(worstAccepted, 0.02);
}

TEST_F(LandmarkAccuracy, EveryKernelPathIsBitExactOnRealFaces)
{
	auto ref = nn::LandmarkNetS8::load(*model_, nn::referenceKernels());
	ASSERT_TRUE(ref) << ref.status().message();
	auto f32 = nn::LandmarkNetF32::load(*model_);
	ASSERT_TRUE(f32);
	int compared = 0;
	for (const nn::KernelSet *fast : { nn::avx2Kernels(), nn::neonKernels() }) {
		if (!fast)
			continue;
		auto net = nn::LandmarkNetS8::load(*model_, *fast);
		ASSERT_TRUE(net) << net.status().message();
		std::vector<float> input(nn::kLandmarkInputValues);
		for (const auto &face : *faces_) {
			inputFor(face, squareFromDetection(face.box), input);
			float a[nn::kLandmarkOutputs], b[nn::kLandmarkOutputs];
			(*ref)->setInput(input.data());
			(*ref)->run(a);
			(*net)->setInput(input.data());
			(*net)->run(b);
			for (int i = 0; i < nn::kLandmarkOutputs; ++i)
				ASSERT_EQ(a[i], b[i]) << fast->name << " output " << i << " on " << face.photo;
		}
		++compared;
	}
	if (compared == 0)
		GTEST_SKIP() << "this CPU runs only the reference path";
}

TEST_F(LandmarkAccuracy, FloatNetworkMatchesOpenCvDnn)
{
	auto f32 = nn::LandmarkNetF32::load(*model_);
	ASSERT_TRUE(f32);
	auto cvnet = buildOpenCvLandmarkNet(*model_);
	ASSERT_TRUE(cvnet) << cvnet.status().message();
	std::vector<float> input(nn::kLandmarkInputValues);
	for (std::size_t n = 0; n < std::min<std::size_t>(4, faces_->size()); ++n) {
		inputFor((*faces_)[n], squareFromDetection((*faces_)[n].box), input);
		float a[nn::kLandmarkOutputs], b[nn::kLandmarkOutputs];
		f32->run(input.data(), a);
		runOpenCvLandmarkNet(*cvnet, input.data(), b);
		for (int i = 0; i < nn::kLandmarkOutputs; ++i)
			ASSERT_NEAR(a[i], b[i], 1e-4f) << "output " << i;
	}
}

TEST_F(LandmarkAccuracy, LoadersRefuseMissingAndMisshapenTensors)
{
	nn::ModelFile broken;
	for (const nn::Tensor &t : model_->tensors()) {
		std::vector<int> shape = t.shape;
		if (t.name == "dense1/conv2/pointwise_filter")
			shape = { 1, 1, 32, 128 }; // same bytes, wrong shape
		if (t.name == "q/fc/scales")
			continue;
		ASSERT_TRUE(broken.add(t.name, t.dtype, shape, std::span<const std::byte>(t.data)));
	}
	auto net = nn::LandmarkNetS8::load(broken, nn::referenceKernels());
	ASSERT_FALSE(net);
	EXPECT_NE(net.status().message().find("'q/fc/scales' is missing"), std::string::npos) << net.status().message();
	auto f = nn::LandmarkNetF32::load(broken);
	ASSERT_FALSE(f);
	EXPECT_NE(f.status().message().find("'dense1/conv2/pointwise_filter' is f32 [1, 1, 32, 128], expected f32 [1, 1, 64, 64]"),
		  std::string::npos)
		<< f.status().message();
}

} // namespace
} // namespace moodcam
