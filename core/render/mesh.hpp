// A triangle mesh as the rasterizer sees it, and the pinhole camera it is seen through.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <span>

namespace moodcam::render {

// Pinhole camera in OpenCV's convention: x right, y down, z forward (into the scene), pixels with
// (0, 0) at the centre of the top-left pixel. A point P projects to (focalPx·Px/Pz + cx, focalPx·Py/Pz + cy).
struct Camera {
	float focalPx = 1000.0f;
	float cx = 0.0f;
	float cy = 0.0f;
	int width = 0;
	int height = 0;
};

using Triangle = std::array<int, 3>;

// Borrowed mesh data. positions and normals are in camera space, one per vertex; triangles index
// positions, triangleUvs index uvs (a vertex can have different UVs in different triangles, as in OBJ).
struct MeshView {
	std::span<const Eigen::Vector3f> positions;
	std::span<const Eigen::Vector3f> normals;
	std::span<const Triangle> triangles;
	std::span<const Triangle> triangleUvs;
	std::span<const Eigen::Vector2f> uvs; // [0,1]², v up (OBJ)
};

} // namespace moodcam::render
