// moodcam-import-face: the ICT Face Model (Light folder or upstream FaceXModel/) → the box's face model file.
//
// Keeps the face region (vertices 0..9408, polygons 0..9229), the 53 expression deltas, the first N
// identity modes (default 50), the 68 landmark vertices, a row of contour candidates per jaw
// landmark and the 4 key lip vertices, and writes them as "face/..." tensors of a model file.
#include "core/fit/face_model.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

using namespace moodcam;
using namespace moodcam::fit;
namespace fs = std::filesystem;

namespace {

constexpr int kFaceVertices = 9409;
constexpr int kFacePolygons = 9230;
// Mid-line vertices of iBUG 51, 62, 66, 57 (outer upper, inner upper, inner lower, outer lower lip).
constexpr std::array<int, kNumKeyLipVertices> kKeyLipLandmarks = { 51, 62, 66, 57 };
// Height (cm) of the centre the jaw line curves around, for telling its outside from its inside.
constexpr float kJawCentreY = 2.0f;

[[noreturn]] void die(const std::string &message)
{
	std::fprintf(stderr, "moodcam-import-face: error: %s\n", message.c_str());
	std::exit(1);
}

struct Obj {
	std::vector<Eigen::Vector3f> vertices;
	std::vector<Eigen::Vector2f> uvs;
	std::vector<std::vector<std::pair<int, int>>> polygons; // (vertex, uv), 0-based
};

// Reads the first maxVertices "v" lines and, when wanted, "vt" and the first maxPolygons "f" lines.
Obj readObj(const fs::path &path, int maxVertices, bool faces, int maxPolygons)
{
	std::ifstream in(path);
	if (!in)
		die("cannot open '" + path.string() + "'");
	Obj obj;
	std::string line;
	int lineNo = 0;
	while (std::getline(in, line)) {
		++lineNo;
		const auto fail = [&](const char *what) { die("'" + path.string() + "' line " + std::to_string(lineNo) + ": " + what); };
		if (line.rfind("v ", 0) == 0) {
			if (static_cast<int>(obj.vertices.size()) >= maxVertices)
				continue;
			Eigen::Vector3f v;
			char *p = line.data() + 2, *end = nullptr;
			for (int k = 0; k < 3; ++k, p = end) {
				v[k] = std::strtof(p, &end);
				if (end == p)
					fail("vertex needs three numbers");
			}
			if (!v.allFinite())
				fail("vertex is not finite");
			obj.vertices.push_back(v);
		} else if (faces && line.rfind("vt ", 0) == 0) {
			Eigen::Vector2f t;
			char *p = line.data() + 3, *end = nullptr;
			for (int k = 0; k < 2; ++k, p = end) {
				t[k] = std::strtof(p, &end);
				if (end == p)
					fail("texture coordinate needs two numbers");
			}
			obj.uvs.push_back(t);
		} else if (faces && line.rfind("f ", 0) == 0) {
			if (static_cast<int>(obj.polygons.size()) >= maxPolygons)
				continue;
			std::istringstream words(line.substr(2));
			std::string word;
			std::vector<std::pair<int, int>> poly;
			while (words >> word) {
				int v = 0, t = 0;
				if (std::sscanf(word.c_str(), "%d/%d", &v, &t) != 2)
					fail("polygon corner needs vertex/uv indices");
				poly.emplace_back(v - 1, t - 1);
			}
			if (poly.size() < 3)
				fail("polygon has fewer than 3 corners");
			obj.polygons.push_back(std::move(poly));
		}
	}
	if (static_cast<int>(obj.vertices.size()) < maxVertices)
		die("'" + path.string() + "' has " + std::to_string(obj.vertices.size()) + " vertices, expected at least " +
		    std::to_string(maxVertices));
	return obj;
}

std::vector<int> intList(const nlohmann::json &j, const char *key, const fs::path &path)
{
	if (!j.contains(key) || !j[key].is_array())
		die("'" + path.string() + "' has no list '" + key + "'");
	std::vector<int> out;
	for (const auto &x : j[key]) {
		if (!x.is_number_integer())
			die("'" + path.string() + "': '" + key + "' holds a non-integer");
		out.push_back(x.get<int>());
	}
	return out;
}

// Contour row of jaw landmark j: face vertices in the plane through the landmark that holds the
// viewing axis (z) and the jaw's outward direction o_j in the frontal picture, one per step of the
// angle atan2(q·o_j, q.z) around the head's axis, from up to 35° in front of the landmark to 25°
// behind it. A turned or nodding head's silhouette passes through the row; the fitter finds it.
std::array<int, kMaxContourCandidates> contourRow(const std::vector<Eigen::Vector3f> &v, const std::vector<int> &landmarks, int j)
{
	std::array<int, kMaxContourCandidates> row;
	row.fill(-1);
	const int landmarkVertex = landmarks[j];
	const Eigen::Vector3f p = v[landmarkVertex];
	// Tangent of the jaw line in the frontal picture (x, y), and the outward direction across it.
	const Eigen::Vector3f &before = v[landmarks[std::max(j - 1, 0)]], &after = v[landmarks[std::min(j + 1, kNumContourLandmarks - 1)]];
	Eigen::Vector2f tangent(after.x() - before.x(), after.y() - before.y());
	tangent.normalize();
	Eigen::Vector2f outward(tangent.y(), -tangent.x());
	if (outward.dot(Eigen::Vector2f(p.x(), p.y() - kJawCentreY)) < 0.0f)
		outward = -outward;
	constexpr float kAxisZ = 0.0f; // the head's vertical axis lies behind the face (cm)
	constexpr float kBandCm = 0.35f;
	constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;
	const auto along = [&](const Eigen::Vector3f &q) { return outward.dot(Eigen::Vector2f(q.x(), q.y())); };
	const auto angle = [&](const Eigen::Vector3f &q) { return std::atan2(along(q), q.z() - kAxisZ); };
	const float ap = angle(p), a0 = ap - 35.0f * kDeg, a1 = ap + 25.0f * kDeg;
	const float radiusP = std::hypot(along(p), p.z() - kAxisZ);
	std::vector<float> bestDistance(kMaxContourCandidates, 1e9f);
	for (int i = 0; i < static_cast<int>(v.size()); ++i) {
		const Eigen::Vector3f &q = v[i];
		const float off = std::fabs(tangent.dot(Eigen::Vector2f(q.x() - p.x(), q.y() - p.y())));
		const float a = angle(q);
		// Within 2.5 cm of the landmark's distance from the axis, and not further in than 2.3 cm (the
		// chin rows would otherwise reach the lips, whose undersides face away from the camera).
		if (off >= kBandCm || a < a0 || a >= a1 || std::fabs(std::hypot(along(q), q.z() - kAxisZ) - radiusP) > 2.5f ||
		    along(q) < along(p) - 2.3f)
			continue;
		const int bin = std::min(kMaxContourCandidates - 1, static_cast<int>((a - a0) / (a1 - a0) * kMaxContourCandidates));
		if (off < bestDistance[bin]) {
			bestDistance[bin] = off;
			row[bin] = i;
		}
	}
	// Keep the landmark's own vertex and pack the row (front to side, no gaps).
	row[std::min(kMaxContourCandidates - 1, static_cast<int>((ap - a0) / (a1 - a0) * kMaxContourCandidates))] = landmarkVertex;
	std::stable_partition(row.begin(), row.end(), [](int x) { return x >= 0; });
	return row;
}

struct Args {
	fs::path model, indices, out;
	int identities = kDefaultIdentityModes;
};

Args parseArgs(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		const auto value = [&]() -> std::string {
			if (i + 1 >= argc)
				die(k + " needs a value");
			return argv[++i];
		};
		if (k == "--model")
			a.model = value();
		else if (k == "--indices")
			a.indices = value();
		else if (k == "--out")
			a.out = value();
		else if (k == "--identities") {
			const std::string v = value();
			char *end = nullptr;
			const long n = std::strtol(v.c_str(), &end, 10);
			if (*end || n < 0 || n > kMaxIdentityModes)
				die("--identities '" + v + "' must be 0.." + std::to_string(kMaxIdentityModes));
			a.identities = static_cast<int>(n);
		} else if (k == "-h" || k == "--help") {
			std::printf("usage: moodcam-import-face --model DIR [--indices vertex_indices.json] [--identities N] --out FILE\n"
				    "  DIR: ict-face-model-light/ (neutral.obj, expressions/, identities/) or ICT-FaceKit FaceXModel/\n");
			std::exit(0);
		} else
			die("unknown argument '" + k + "'");
	}
	if (a.model.empty() || a.out.empty())
		die("--model and --out are required (see --help)");
	return a;
}

} // namespace

int main(int argc, char **argv)
{
	const Args args = parseArgs(argc, argv);
	// The Light folder keeps shapes in sub-folders; the upstream folder keeps them beside the mesh.
	const bool light = fs::exists(args.model / "neutral.obj");
	const fs::path neutralPath = light ? args.model / "neutral.obj" : args.model / "generic_neutral_mesh.obj";
	const fs::path expressionDir = light ? args.model / "expressions" : args.model;
	const fs::path identityDir = light ? args.model / "identities" : args.model;
	const fs::path indicesPath = !args.indices.empty() ? args.indices : args.model / "vertex_indices.json";
	if (!fs::exists(neutralPath))
		die("'" + args.model.string() + "' holds neither neutral.obj nor generic_neutral_mesh.obj");
	if (!fs::exists(indicesPath))
		die("'" + indicesPath.string() + "' not found (an upstream FaceXModel/ needs --indices, e.g. the Light folder's)");

	nlohmann::json indices;
	try {
		std::ifstream(indicesPath) >> indices;
	} catch (const std::exception &e) {
		die("'" + indicesPath.string() + "' is not valid JSON: " + e.what());
	}
	if (!indices.contains("expressions") || !indices["expressions"].is_array() ||
	    indices["expressions"].size() != static_cast<std::size_t>(kNumExpressions))
		die("'" + indicesPath.string() + "': 'expressions' must list " + std::to_string(kNumExpressions) + " names");
	const std::vector<int> landmarks = intList(indices, "landmarks_ibug68", indicesPath);
	if (landmarks.size() != static_cast<std::size_t>(kNumLandmarks))
		die("'" + indicesPath.string() + "': 'landmarks_ibug68' has " + std::to_string(landmarks.size()) + " entries, expected 68");

	FaceModel m;
	const Obj neutral = readObj(neutralPath, kFaceVertices, true, kFacePolygons);
	if (static_cast<int>(neutral.polygons.size()) < kFacePolygons)
		die("'" + neutralPath.string() + "' has " + std::to_string(neutral.polygons.size()) + " polygons, expected " +
		    std::to_string(kFacePolygons));
	m.vertexCount = kFaceVertices;
	m.neutral = neutral.vertices;
	// UVs used by the kept polygons, renumbered in order of first use; quads become two triangles.
	std::unordered_map<int, int> uvIndex;
	for (const auto &poly : neutral.polygons) {
		std::vector<std::pair<int, int>> corners;
		for (auto [vi, ti] : poly) {
			if (vi < 0 || vi >= kFaceVertices || ti < 0 || ti >= static_cast<int>(neutral.uvs.size()))
				die("'" + neutralPath.string() + "': a face-region polygon uses vertex " + std::to_string(vi + 1) +
				    " / uv " + std::to_string(ti + 1) + " outside the face region");
			auto [it, added] = uvIndex.emplace(ti, static_cast<int>(m.uvs.size()));
			if (added)
				m.uvs.push_back(neutral.uvs[ti]);
			corners.emplace_back(vi, it->second);
		}
		for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
			m.triangles.push_back({ corners[0].first, corners[k].first, corners[k + 1].first });
			m.triangleUvs.push_back({ corners[0].second, corners[k].second, corners[k + 1].second });
		}
	}

	for (int j = 0; j < kNumExpressions; ++j) {
		const std::string name = indices["expressions"][j].get<std::string>();
		m.expressionNames[j] = name;
		const Obj shape = readObj(expressionDir / (name + ".obj"), kFaceVertices, false, 0);
		for (int k = 0; k < kFaceVertices; ++k)
			m.expressionDeltas.push_back(shape.vertices[k] - m.neutral[k]);
	}
	m.identityCount = args.identities;
	for (int i = 0; i < args.identities; ++i) {
		char name[32];
		std::snprintf(name, sizeof name, "identity%03d.obj", i);
		const Obj mode = readObj(identityDir / name, kFaceVertices, false, 0);
		for (int k = 0; k < kFaceVertices; ++k)
			m.identityDeltas.push_back(mode.vertices[k] - m.neutral[k]);
	}
	std::copy(landmarks.begin(), landmarks.end(), m.landmarkVertices.begin());
	for (int j = 0; j < kNumContourLandmarks; ++j)
		m.contourCandidates[j] = contourRow(m.neutral, landmarks, j);
	for (int k = 0; k < kNumKeyLipVertices; ++k)
		m.keyLipVertices[k] = landmarks[kKeyLipLandmarks[k]];

	nn::ModelFile file;
	if (Status s = m.store(file); !s)
		die(s.message());
	if (Status s = file.writeFile(args.out.string()); !s)
		die(s.message());
	int contourTotal = 0;
	for (const auto &row : m.contourCandidates)
		contourTotal += static_cast<int>(std::count_if(row.begin(), row.end(), [](int c) { return c >= 0; }));
	std::printf("moodcam-import-face: %s: %d vertices, %zu triangles, %zu UVs, %d expressions, %d identity modes, "
		    "%d contour candidates\n",
		    args.out.c_str(), m.vertexCount, m.triangles.size(), m.uvs.size(), kNumExpressions, m.identityCount, contourTotal);
	return 0;
}
