// Test meshes with analytic answers: a UV ellipsoid (sphere) with an OBJ-style UV grid.
#pragma once

#include "core/render/rasterizer.hpp"

#include <Eigen/Core>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

namespace moodcam::test {

using render::computeVertexNormals;
using render::MeshView;
using render::Triangle;

struct TestMesh {
	std::vector<Eigen::Vector3f> positions;
	std::vector<Eigen::Vector3f> normals;
	std::vector<Triangle> triangles;
	std::vector<Triangle> triangleUvs;
	std::vector<Eigen::Vector2f> uvs;

	MeshView view() const { return { positions, normals, triangles, triangleUvs, uvs }; }
	void addTriangle(const Triangle &t, const Triangle &tuv)
	{
		triangles.push_back(t);
		triangleUvs.push_back(tuv);
	}
};

// A UV sphere (or ellipsoid, radii per axis) with shared positions and an OBJ-style UV grid whose
// seam is at the back: direction(θ, φ) = (−sinθ sinφ, −cosθ, sinθ cosφ), θ = 0 at the top (−y),
// φ = π facing the camera; u = φ/2π, v = 1 − θ/π. Triangles counter-clockwise from outside.
inline TestMesh makeEllipsoid(const Eigen::Vector3f &centre, const Eigen::Vector3f &radii, int nLon, int nLat)
{
	TestMesh m;
	const auto direction = [](float theta, float phi) {
		return Eigen::Vector3f(-std::sin(theta) * std::sin(phi), -std::cos(theta), std::sin(theta) * std::cos(phi));
	};
	const int bottom = 1 + (nLat - 1) * nLon;
	m.positions.resize(bottom + 1);
	m.positions[0] = centre + radii.cwiseProduct(direction(0.0f, 0.0f));
	m.positions[bottom] = centre + radii.cwiseProduct(direction(std::numbers::pi_v<float>, 0.0f));
	for (int j = 1; j < nLat; ++j)
		for (int i = 0; i < nLon; ++i)
			m.positions[1 + (j - 1) * nLon + i] =
				centre + radii.cwiseProduct(direction(std::numbers::pi_v<float> * j / nLat,
								      2.0f * std::numbers::pi_v<float> * i / nLon));
	for (int j = 0; j <= nLat; ++j)
		for (int i = 0; i <= nLon; ++i) {
			const float u = (j == 0 || j == nLat) ? (i + 0.5f) / nLon : static_cast<float>(i) / nLon;
			m.uvs.emplace_back(u, 1.0f - static_cast<float>(j) / nLat);
		}
	const auto pos = [&](int j, int i) { return j == 0 ? 0 : (j == nLat ? bottom : 1 + (j - 1) * nLon + i % nLon); };
	const auto uv = [&](int j, int i) { return j * (nLon + 1) + i; };
	const auto add = [&](Triangle t, Triangle tuv) {
		// Make the winding outward: the face normal must point away from the centre.
		const Eigen::Vector3f n = (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
		const Eigen::Vector3f out = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f - centre;
		if (n.dot(out) < 0.0f) {
			std::swap(t[1], t[2]);
			std::swap(tuv[1], tuv[2]);
		}
		m.addTriangle(t, tuv);
	};
	for (int j = 0; j < nLat; ++j)
		for (int i = 0; i < nLon; ++i) {
			if (j > 0)
				add({ pos(j, i), pos(j, i + 1), pos(j + 1, i) }, { uv(j, i), uv(j, i + 1), uv(j + 1, i) });
			if (j < nLat - 1)
				add({ pos(j, i + 1), pos(j + 1, i + 1), pos(j + 1, i) }, { uv(j, i + 1), uv(j + 1, i + 1), uv(j + 1, i) });
		}
	m.normals.resize(m.positions.size());
	computeVertexNormals(m.positions, m.triangles, m.normals);
	return m;
}

} // namespace moodcam::test
