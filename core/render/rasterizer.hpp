// CPU rasterizer: a triangle mesh seen through a pinhole camera into a G-buffer of per-pixel depth,
// triangle, perspective-correct barycentrics, UV and normal.
#pragma once

#include "core/base/status.hpp"
#include "core/render/mesh.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <span>
#include <vector>

namespace moodcam::render {

// What the rasterizer leaves per pixel, row-major, width × height. Only depth and triangleId are
// reset for every frame; barycentric, uv and normal hold meaningful values where covered() only.
struct GBuffer {
	int width = 0;
	int height = 0;
	std::vector<float> depth; // camera z of the visible surface, +inf where empty
	std::vector<int> triangleId; // index into MeshView::triangles, -1 where empty
	// Perspective-correct weights of the triangle's vertices in their order in the triangle
	// (λ0 for triangles[t][0], ...); they sum to 1 and interpolate any vertex attribute in 3D.
	std::vector<Eigen::Vector3f> barycentric;
	std::vector<Eigen::Vector2f> uv; // interpolated MeshView::uvs (v up, as in the mesh)
	// Interpolated vertex normals, renormalised; camera space. Where they cancel, (0, 0, −1): facing
	// the camera.
	std::vector<Eigen::Vector3f> normal;

	// Allocates: call at configure time. Leaves every pixel empty.
	void resize(int newWidth, int newHeight);
	// Marks every pixel empty (depth +inf, triangle -1).
	void clear() noexcept;

	std::size_t index(int x, int y) const noexcept { return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + x; }
	bool covered(int x, int y) const noexcept { return triangleId[index(x, y)] >= 0; }
	bool covered(std::size_t i) const noexcept { return triangleId[i] >= 0; }
};

struct RasterizerSettings {
	// Triangles with a vertex at z ≤ nearZ (camera units) are skipped whole, not clipped: the face
	// is far in front of the camera, and skipping keeps every projected coordinate bounded.
	float nearZ = 1e-3f;
	// Skip triangles whose winding appears clockwise from the camera (their outward side faces
	// away). Off by default: the depth test alone gives the right picture for closed meshes.
	bool cullBackFaces = false;
};

// Outward area-weighted vertex normals: n_v = normalise(Σ_t∋v (p1 − p0) × (p2 − p0)), the cross
// product being twice the triangle's area along its normal. Triangles are taken counter-clockwise
// as seen from outside (OBJ convention), so normals point out of a closed mesh.
// positions [V], triangles [T] (indices into positions), normals [V] out. A vertex no valid
// triangle touches (or only degenerate ones) gets (0, 0, 1), so normals are always unit length;
// triangles with an index outside positions are ignored.
void computeVertexNormals(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
			  std::span<Eigen::Vector3f> normals) noexcept;

// Checks the spans of a mesh agree (normals empty or one per position, triangleUvs empty or one
// per triangle) and every index is in range; the message names the first offending triangle.
// rasterize() skips such triangles silently, so a loader should call this once.
[[nodiscard]] Status checkMesh(const MeshView &mesh);

class Rasterizer
{
public:
	// Size of the image rasterize() draws into; the G-buffer must be resized to it.
	[[nodiscard]] Status configure(int width, int height, const RasterizerSettings &settings = {});

	// Clears gbuffer and draws every triangle of mesh with a depth test (nearest z wins, first
	// drawn wins a tie). Pixel (x, y) is covered when its centre (x, y) — integer coordinates, see
	// Camera — is inside a triangle; vertices are snapped to 1/256 pixel and edges evaluated in
	// exact integer arithmetic with the top-left rule, so a pixel centre on an edge shared by two
	// triangles belongs to exactly one of them: no holes, no double coverage.
	// mesh.normals empty: the flat face normal is used. mesh.uvs or triangleUvs empty: uv = (0, 0).
	// Triangles reaching more than 2^20 pixels from the origin after projection are skipped (they
	// are within a hair of the camera plane). Allocates nothing; a gbuffer of the wrong size is a
	// programmer bug (asserted) and is only cleared.
	void rasterize(const MeshView &mesh, const Camera &camera, GBuffer &gbuffer) const noexcept;

	int width() const noexcept { return width_; }
	int height() const noexcept { return height_; }
	const RasterizerSettings &settings() const noexcept { return settings_; }

private:
	int width_ = 0;
	int height_ = 0;
	RasterizerSettings settings_;
};

} // namespace moodcam::render
