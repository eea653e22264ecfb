// Storing, loading and checking the face model; deforming its mesh.
#include "core/fit/face_model.hpp"

#include <cmath>
#include <cstring>

namespace moodcam::fit {

namespace {

using nn::DType;
using nn::ModelFile;

Status bad(const ModelFile &file, const std::string &what) { return invalidArgument("face model '" + file.source() + "': " + what); }

template <typename T> Result<std::span<const T>> tensor(const ModelFile &file, const char *name, DType dtype, std::vector<int> shape)
{
	auto t = file.expect(name, dtype, shape);
	if (!t)
		return t.status();
	return (*t)->as<T>();
}

// A tensor's leading dimension, or -1 when it is missing or has the wrong rank.
int leadingDim(const ModelFile &file, const char *name, std::size_t rank)
{
	const nn::Tensor *t = file.find(name);
	return t && t->shape.size() == rank ? t->shape[0] : -1;
}

template <typename V> Status finite(const std::vector<V> &values, const char *what)
{
	for (const V &v : values)
		if (!v.allFinite())
			return invalidArgument(std::string(what) + " hold a non-finite value");
	return {};
}

Status triangleIndices(const std::vector<render::Triangle> &tris, int limit, const char *what)
{
	for (std::size_t t = 0; t < tris.size(); ++t)
		for (int i : tris[t])
			if (i < 0 || i >= limit)
				return invalidArgument(std::string(what) + " " + std::to_string(t) + " uses index " + std::to_string(i) +
						       " of " + std::to_string(limit));
	return {};
}

template <typename Vec> std::span<const float> floatsOf(const std::vector<Vec> &v)
{
	return { v.empty() ? nullptr : v.front().data(), v.size() * Vec::SizeAtCompileTime };
}

} // namespace

int FaceModel::expressionIndex(std::string_view name) const noexcept
{
	for (int j = 0; j < kNumExpressions; ++j)
		if (expressionNames[j] == name)
			return j;
	return -1;
}

Status FaceModel::validate() const
{
	const auto v = static_cast<std::size_t>(vertexCount);
	if (vertexCount <= 0 || neutral.size() != v)
		return invalidArgument("neutral mesh has " + std::to_string(neutral.size()) + " vertices, expected " +
				       std::to_string(vertexCount));
	if (expressionDeltas.size() != v * kNumExpressions)
		return invalidArgument("expression deltas: " + std::to_string(expressionDeltas.size() / std::max<std::size_t>(v, 1)) +
				       " shapes, expected " + std::to_string(kNumExpressions));
	if (identityCount < 0 || identityCount > kMaxIdentityModes || identityDeltas.size() != v * identityCount)
		return invalidArgument("identity modes: " + std::to_string(identityCount) + " (at most " +
				       std::to_string(kMaxIdentityModes) + ") with " + std::to_string(identityDeltas.size()) + " vertices");
	if (triangles.empty() || triangles.size() != triangleUvs.size())
		return invalidArgument("mesh has " + std::to_string(triangles.size()) + " triangles and " +
				       std::to_string(triangleUvs.size()) + " UV triangles");
	if (Status s = finite(neutral, "neutral vertices"); !s)
		return s;
	if (Status s = finite(expressionDeltas, "expression deltas"); !s)
		return s;
	if (Status s = finite(identityDeltas, "identity modes"); !s)
		return s;
	if (Status s = finite(uvs, "UVs"); !s)
		return s;
	if (Status s = triangleIndices(triangles, vertexCount, "triangle"); !s)
		return s;
	if (Status s = triangleIndices(triangleUvs, static_cast<int>(uvs.size()), "UV triangle"); !s)
		return s;
	for (int i = 0; i < kNumLandmarks; ++i)
		if (landmarkVertices[i] < 0 || landmarkVertices[i] >= vertexCount)
			return invalidArgument("landmark " + std::to_string(i) + " is vertex " + std::to_string(landmarkVertices[i]) +
					       " of " + std::to_string(vertexCount));
	for (int j = 0; j < kNumContourLandmarks; ++j) {
		if (contourCandidates[j][0] < 0)
			return invalidArgument("contour landmark " + std::to_string(j) + " has no candidate vertex");
		for (int c : contourCandidates[j])
			if (c < -1 || c >= vertexCount)
				return invalidArgument("contour landmark " + std::to_string(j) + " uses vertex " + std::to_string(c));
	}
	for (int k : keyLipVertices)
		if (k < 0 || k >= vertexCount)
			return invalidArgument("key lip vertex " + std::to_string(k) + " of " + std::to_string(vertexCount));
	for (int j = 0; j < kNumExpressions; ++j)
		if (expressionNames[j].empty() || expressionNames[j].size() >= kMaxExpressionName)
			return invalidArgument("expression " + std::to_string(j) + " has name '" + expressionNames[j] + "'");
	return {};
}

Status FaceModel::store(ModelFile &file) const
{
	if (Status s = validate(); !s)
		return s.withContext("face model");
	const int v = vertexCount, t = static_cast<int>(triangles.size());
	const std::int32_t version = kFaceModelVersion;
	std::vector<std::int8_t> names(kNumExpressions * kMaxExpressionName, 0);
	for (int j = 0; j < kNumExpressions; ++j)
		std::memcpy(names.data() + j * kMaxExpressionName, expressionNames[j].data(), expressionNames[j].size());
	std::vector<std::int32_t> contour;
	for (const auto &row : contourCandidates)
		contour.insert(contour.end(), row.begin(), row.end());
	const auto ints = [](const std::vector<render::Triangle> &tris) {
		return std::span<const std::int32_t>(tris.front().data(), tris.size() * 3);
	};
	Status s;
	const auto add = [&](Status next) {
		if (s)
			s = std::move(next);
	};
	add(file.add<std::int32_t>("face/version", DType::S32, { 1 }, std::span(&version, 1)));
	add(file.add("face/neutral", DType::F32, { v, 3 }, floatsOf(neutral)));
	add(file.add("face/expressions", DType::F32, { kNumExpressions, v, 3 }, floatsOf(expressionDeltas)));
	add(file.add("face/identities", DType::F32, { identityCount, v, 3 }, floatsOf(identityDeltas)));
	add(file.add("face/uvs", DType::F32, { static_cast<int>(uvs.size()), 2 }, floatsOf(uvs)));
	add(file.add("face/triangles", DType::S32, { t, 3 }, ints(triangles)));
	add(file.add("face/triangle_uvs", DType::S32, { t, 3 }, ints(triangleUvs)));
	add(file.add<std::int32_t>("face/landmarks", DType::S32, { kNumLandmarks }, landmarkVertices));
	add(file.add<std::int32_t>("face/contour", DType::S32, { kNumContourLandmarks, kMaxContourCandidates }, contour));
	add(file.add<std::int32_t>("face/key_lips", DType::S32, { kNumKeyLipVertices }, keyLipVertices));
	add(file.add<std::int8_t>("face/expression_names", DType::S8, { kNumExpressions, static_cast<int>(kMaxExpressionName) }, names));
	return s;
}

Result<FaceModel> FaceModel::load(const ModelFile &file, int maxIdentityModes)
{
	auto version = tensor<std::int32_t>(file, "face/version", DType::S32, { 1 });
	if (!version)
		return version.status();
	if ((*version)[0] != static_cast<std::int32_t>(kFaceModelVersion))
		return bad(file, "face model version " + std::to_string((*version)[0]) + ", this firmware reads version " +
					 std::to_string(kFaceModelVersion));
	FaceModel m;
	m.vertexCount = leadingDim(file, "face/neutral", 2);
	const int t = leadingDim(file, "face/triangles", 2), u = leadingDim(file, "face/uvs", 2);
	const int storedModes = leadingDim(file, "face/identities", 3);
	if (m.vertexCount <= 0 || t <= 0 || u <= 0 || storedModes < 0)
		return bad(file, "neutral mesh, triangles, UVs or identity modes missing or of the wrong rank");
	m.identityCount = std::min({ storedModes, maxIdentityModes, kMaxIdentityModes });
	const int v = m.vertexCount;

	const auto vectors3 = [&](const char *name, std::vector<int> shape, std::size_t count,
				  std::vector<Eigen::Vector3f> &out) -> Status {
		auto data = tensor<float>(file, name, DType::F32, std::move(shape));
		if (!data)
			return data.status();
		out.resize(count);
		std::memcpy(out.data()->data(), data->data(), count * 3 * sizeof(float));
		return {};
	};
	if (Status s = vectors3("face/neutral", { v, 3 }, v, m.neutral); !s)
		return s;
	if (Status s = vectors3("face/expressions", { kNumExpressions, v, 3 }, std::size_t(v) * kNumExpressions, m.expressionDeltas); !s)
		return s;
	if (Status s = vectors3("face/identities", { storedModes, v, 3 }, std::size_t(v) * m.identityCount, m.identityDeltas); !s)
		return s;
	auto uvs = tensor<float>(file, "face/uvs", DType::F32, { u, 2 });
	auto tris = tensor<std::int32_t>(file, "face/triangles", DType::S32, { t, 3 });
	auto triUvs = tensor<std::int32_t>(file, "face/triangle_uvs", DType::S32, { t, 3 });
	auto landmarks = tensor<std::int32_t>(file, "face/landmarks", DType::S32, { kNumLandmarks });
	auto contour = tensor<std::int32_t>(file, "face/contour", DType::S32, { kNumContourLandmarks, kMaxContourCandidates });
	auto lips = tensor<std::int32_t>(file, "face/key_lips", DType::S32, { kNumKeyLipVertices });
	auto names =
		tensor<std::int8_t>(file, "face/expression_names", DType::S8, { kNumExpressions, static_cast<int>(kMaxExpressionName) });
	for (const Status *s :
	     { &uvs.status(), &tris.status(), &triUvs.status(), &landmarks.status(), &contour.status(), &lips.status(), &names.status() })
		if (!*s)
			return *s;
	m.uvs.resize(u);
	std::memcpy(m.uvs.data()->data(), uvs->data(), std::size_t(u) * 2 * sizeof(float));
	m.triangles.resize(t);
	m.triangleUvs.resize(t);
	std::memcpy(m.triangles.data(), tris->data(), std::size_t(t) * 3 * sizeof(std::int32_t));
	std::memcpy(m.triangleUvs.data(), triUvs->data(), std::size_t(t) * 3 * sizeof(std::int32_t));
	std::copy(landmarks->begin(), landmarks->end(), m.landmarkVertices.begin());
	for (int j = 0; j < kNumContourLandmarks; ++j)
		for (int c = 0; c < kMaxContourCandidates; ++c)
			m.contourCandidates[j][c] = (*contour)[j * kMaxContourCandidates + c];
	std::copy(lips->begin(), lips->end(), m.keyLipVertices.begin());
	for (int j = 0; j < kNumExpressions; ++j) {
		const char *p = reinterpret_cast<const char *>(names->data()) + j * kMaxExpressionName;
		m.expressionNames[j].assign(p, strnlen(p, kMaxExpressionName));
	}
	if (Status s = m.validate(); !s)
		return bad(file, s.message());
	return m;
}

void deformMesh(const FaceModel &model, std::span<const float> identity, std::span<const float> expression,
		std::span<Eigen::Vector3f> out) noexcept
{
	const int v = model.vertexCount;
	std::copy(model.neutral.begin(), model.neutral.end(), out.begin());
	const int modes = std::min<int>(model.identityCount, static_cast<int>(identity.size()));
	for (int i = 0; i < modes; ++i)
		if (identity[i] != 0.0f)
			for (int k = 0; k < v; ++k)
				out[k] += identity[i] * model.identityDelta(i, k);
	const int shapes = std::min<int>(kNumExpressions, static_cast<int>(expression.size()));
	for (int j = 0; j < shapes; ++j)
		if (expression[j] != 0.0f)
			for (int k = 0; k < v; ++k)
				out[k] += expression[j] * model.expressionDelta(j, k);
}

} // namespace moodcam::fit
