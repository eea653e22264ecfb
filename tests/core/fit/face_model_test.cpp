// The imported face model: what the bundle holds, the round trip, and refusal of bad bundles.
#include "core/fit/face_model.hpp"

#include "core/fit/face_fitter.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <filesystem>

namespace moodcam::fit {
namespace {

const std::string kFaceModel = std::string(MOODCAM_MODEL_DIR) + "/face_model.mcm";

class FaceModelTest : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (!std::filesystem::exists(kFaceModel))
			GTEST_SKIP() << kFaceModel << " not built (the native build imports it)";
		auto file = nn::ModelFile::readFile(kFaceModel);
		ASSERT_TRUE(file) << file.status().message();
		file_ = std::move(*file);
		auto model = FaceModel::load(file_);
		ASSERT_TRUE(model) << model.status().message();
		model_ = std::move(*model);
	}

	// A copy of the bundle with one tensor replaced.
	nn::ModelFile withTensor(const std::string &name, nn::DType dtype, std::vector<int> shape, std::span<const std::byte> data)
	{
		nn::ModelFile out;
		for (const nn::Tensor &t : file_.tensors()) {
			if (t.name != name) {
				EXPECT_TRUE(out.add(t.name, t.dtype, t.shape, t.data));
			}
		}
		EXPECT_TRUE(out.add(name, dtype, std::move(shape), data));
		auto bytes = out.serialize();
		return nn::ModelFile::parse(bytes, "edited.mcm").value();
	}

	nn::ModelFile file_;
	FaceModel model_;
};

TEST_F(FaceModelTest, HoldsTheFaceRegionAndItsIndices)
{
	EXPECT_EQ(model_.vertexCount, 9409);
	EXPECT_EQ(model_.triangles.size(), 2u * 9230u); // all quads, split in two
	EXPECT_EQ(model_.uvs.size(), 9547u);
	EXPECT_EQ(model_.identityCount, kDefaultIdentityModes);
	EXPECT_EQ(model_.expressionNames[0], "browDown_L");
	EXPECT_GE(model_.expressionIndex("jawOpen"), 0);
	EXPECT_EQ(model_.expressionIndex("noSuchShape"), -1);
	// DESIGN: the key lip vertices are the mid-line ones of iBUG 51, 62, 66, 57.
	EXPECT_EQ(model_.keyLipVertices, (std::array<int, 4> { 0, 5533, 5517, 5518 }));
	for (int i : { 51, 62, 66, 57 })
		EXPECT_EQ(model_.landmarkVertices[i], model_.keyLipVertices[i == 51 ? 0 : i == 62 ? 1 : i == 66 ? 2 : 3]);
	// jawOpen moves the chin down (cm, +y up) and the forehead hardly at all.
	const int chin = model_.landmarkVertices[ibug::kChin];
	EXPECT_LT(model_.expressionDelta(model_.expressionIndex("jawOpen"), chin).y(), -1.0f);
	EXPECT_LT(model_.expressionDelta(model_.expressionIndex("jawOpen"), model_.landmarkVertices[27]).norm(), 0.2f);
}

TEST_F(FaceModelTest, ContourRowsRunThroughTheJawLandmarks)
{
	for (int j = 0; j < kNumContourLandmarks; ++j) {
		const auto &row = model_.contourCandidates[j];
		const int count = static_cast<int>(std::count_if(row.begin(), row.end(), [](int c) { return c >= 0; }));
		EXPECT_GE(count, 8) << "jaw landmark " << j;
		EXPECT_NE(std::find(row.begin(), row.end(), model_.landmarkVertices[j]), row.end()) << "jaw landmark " << j;
		// A row runs from the front of the face towards its side (or under the chin), near the landmark.
		const Eigen::Vector3f p = model_.neutral[model_.landmarkVertices[j]];
		EXPECT_GT(model_.neutral[row[0]].z(), model_.neutral[row[count - 1]].z()) << "jaw landmark " << j;
		for (int k = 0; k < count; ++k) {
			const Eigen::Vector3f q = model_.neutral[row[k]];
			EXPECT_LT((q - p).norm(), 6.0f) << j;
			if (std::fabs(p.x()) > 1.0f) {
				EXPECT_GT(q.x() * p.x(), 0.0f) << j;
			}
		}
	}
}

TEST_F(FaceModelTest, FrontalSilhouetteIsNearTheDesignedJawVertices)
{
	// Seen from the front at 60 cm, the silhouette of each row lies within 6 px (0.6 cm) of the vertex
	// the model's authors chose for a frontal face.
	const Eigen::Matrix3f r = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal();
	const Eigen::Vector3f t(0.0f, 0.0f, 60.0f);
	std::vector<Eigen::Vector3f> normals(model_.vertexCount, Eigen::Vector3f::Zero());
	for (const auto &tri : model_.triangles) {
		const Eigen::Vector3f n =
			(model_.neutral[tri[1]] - model_.neutral[tri[0]]).cross(model_.neutral[tri[2]] - model_.neutral[tri[0]]);
		for (int i : tri)
			normals[i] += n;
	}
	for (int j = 0; j < kNumContourLandmarks; ++j) {
		std::array<Eigen::Vector3f, kMaxContourCandidates> pos, nrm;
		int n = 0;
		for (int c : model_.contourCandidates[j])
			if (c >= 0)
				pos[n] = r * model_.neutral[c] + t, nrm[n] = r * normals[c].normalized(), ++n;
		const ContourPoint cp = silhouettePoint(pos.data(), nrm.data(), n);
		const Eigen::Vector3f s = (1.0f - cp.t) * pos[cp.first] + cp.t * pos[std::min(cp.first + 1, n - 1)];
		// Compared in the picture (f = 600 px at 60 cm: 10 px per cm), where the detector puts its points.
		const Eigen::Vector3f d = r * model_.neutral[model_.landmarkVertices[j]] + t;
		const float px = 600.0f * std::hypot(s.x() / s.z() - d.x() / d.z(), s.y() / s.z() - d.y() / d.z());
		EXPECT_LT(px, 6.0f) << "jaw landmark " << j;
	}
}

TEST_F(FaceModelTest, StoresAndLoadsTheSameModel)
{
	nn::ModelFile out;
	ASSERT_TRUE(model_.store(out));
	auto bytes = out.serialize();
	auto again = nn::ModelFile::parse(bytes, "again.mcm");
	ASSERT_TRUE(again);
	auto m = FaceModel::load(*again, 20);
	ASSERT_TRUE(m) << m.status().message();
	EXPECT_EQ(m->identityCount, 20);
	EXPECT_EQ(m->neutral, model_.neutral);
	EXPECT_EQ(m->triangles, model_.triangles);
	EXPECT_EQ(m->contourCandidates, model_.contourCandidates);
	EXPECT_EQ(m->identityDelta(19, 100), model_.identityDelta(19, 100));
}

TEST_F(FaceModelTest, RefusesBadBundlesByName)
{
	const auto refused = [&](const nn::ModelFile &f) {
		auto m = FaceModel::load(f);
		EXPECT_FALSE(m);
		return m ? std::string() : m.status().message();
	};
	const std::int32_t version = 99;
	EXPECT_NE(refused(withTensor("face/version", nn::DType::S32, { 1 }, std::as_bytes(std::span(&version, 1)))).find("version 99"),
		  std::string::npos);
	std::vector<std::int32_t> landmarks(model_.landmarkVertices.begin(), model_.landmarkVertices.end());
	landmarks[30] = 20000;
	EXPECT_NE(refused(withTensor("face/landmarks", nn::DType::S32, { 68 }, std::as_bytes(std::span(landmarks)))).find("landmark 30"),
		  std::string::npos);
	std::vector<std::int32_t> tris(model_.triangles.size() * 3, 0);
	tris[7] = -1;
	EXPECT_NE(refused(withTensor("face/triangles", nn::DType::S32, { static_cast<int>(model_.triangles.size()), 3 },
				     std::as_bytes(std::span(tris))))
			  .find("triangle 2"),
		  std::string::npos);
	std::vector<float> neutral(3 * 10, 0.0f);
	EXPECT_NE(
		refused(withTensor("face/neutral", nn::DType::F32, { 10, 3 }, std::as_bytes(std::span(neutral)))).find("face/expressions"),
		std::string::npos);
	std::vector<float> nanNeutral(3 * model_.vertexCount, 0.0f);
	nanNeutral[5] = std::numeric_limits<float>::quiet_NaN();
	EXPECT_NE(refused(withTensor("face/neutral", nn::DType::F32, { model_.vertexCount, 3 }, std::as_bytes(std::span(nanNeutral))))
			  .find("non-finite"),
		  std::string::npos);
	nn::ModelFile empty;
	EXPECT_NE(refused(empty).find("face/version"), std::string::npos);
	// The message names the file.
	EXPECT_NE(refused(withTensor("face/landmarks", nn::DType::S32, { 68 }, std::as_bytes(std::span(landmarks)))).find("edited.mcm"),
		  std::string::npos);
}

} // namespace
} // namespace moodcam::fit
