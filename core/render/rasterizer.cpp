// Bounding-box rasterization with exact integer edge functions, then one pass that turns the
// winning triangle and barycentrics of each pixel into UV and normal.
#include "core/render/rasterizer.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <string>

namespace moodcam::render {

namespace {

constexpr int kSubpixelBits = 8;
constexpr double kSubpixelScale = 1 << kSubpixelBits;
// Largest |screen coordinate| in pixels. Snapped coordinates then stay below 2^28, differences
// below 2^29 and every edge-function product below 2^58, so int64 arithmetic is exact.
constexpr double kGuardBandPx = 1 << 20;
constexpr int kMaxImageSide = 1 << 14;

struct SnappedVertex {
	std::int64_t x;
	std::int64_t y;
};

// Projection in double, rounded to the 1/256 pixel grid. Every triangle that shares a vertex
// computes the same snapped position for it, which is what makes shared edges watertight.
bool project(const Eigen::Vector3f &p, const Camera &camera, SnappedVertex &out) noexcept
{
	const double z = p.z();
	const double sx = static_cast<double>(camera.focalPx) * p.x() / z + camera.cx;
	const double sy = static_cast<double>(camera.focalPx) * p.y() / z + camera.cy;
	if (!(std::abs(sx) < kGuardBandPx && std::abs(sy) < kGuardBandPx)) // also rejects NaN
		return false;
	out.x = std::llround(sx * kSubpixelScale);
	out.y = std::llround(sy * kSubpixelScale);
	return true;
}

// E_ab(p) = (b − a) × (p − a): positive on the side of a→b where a triangle of positive area
// lies, zero on the line. Exact for snapped coordinates, and E_ba(p) = −E_ab(p).
std::int64_t edge(const SnappedVertex &a, const SnappedVertex &b, std::int64_t px, std::int64_t py) noexcept
{
	return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
}

// Top-left rule for a triangle of positive area (clockwise on screen, y down): a pixel centre
// exactly on an edge belongs to the triangle only if the edge is a top edge (horizontal, going
// right) or a left edge (going up). The neighbour across the edge walks it the other way, so
// exactly one of the two owns it. Returned as the bias that turns "≥ 0 or > 0" into "≥ 0".
std::int64_t fillBias(const SnappedVertex &a, const SnappedVertex &b) noexcept
{
	const std::int64_t dx = b.x - a.x;
	const std::int64_t dy = b.y - a.y;
	const bool topLeft = dy < 0 || (dy == 0 && dx > 0);
	return topLeft ? 0 : -1;
}

// Floor and ceiling of v / 256 for negative v too (>> on a negative value is arithmetic in C++20).
int floorPixel(std::int64_t v) noexcept { return static_cast<int>(v >> kSubpixelBits); }
int ceilPixel(std::int64_t v) noexcept { return -static_cast<int>((-v) >> kSubpixelBits); }

bool validTriangle(const Triangle &t, std::size_t vertexCount) noexcept
{
	return static_cast<std::size_t>(t[0]) < vertexCount && static_cast<std::size_t>(t[1]) < vertexCount &&
	       static_cast<std::size_t>(t[2]) < vertexCount;
}

} // namespace

void GBuffer::resize(int newWidth, int newHeight)
{
	width = std::max(newWidth, 0);
	height = std::max(newHeight, 0);
	const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
	depth.assign(n, std::numeric_limits<float>::infinity());
	triangleId.assign(n, -1);
	barycentric.assign(n, Eigen::Vector3f::Zero());
	uv.assign(n, Eigen::Vector2f::Zero());
	normal.assign(n, Eigen::Vector3f::Zero());
}

void GBuffer::clear() noexcept
{
	std::fill(depth.begin(), depth.end(), std::numeric_limits<float>::infinity());
	std::fill(triangleId.begin(), triangleId.end(), -1);
}

void computeVertexNormals(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
			  std::span<Eigen::Vector3f> normals) noexcept
{
	assert(normals.size() == positions.size());
	const std::size_t n = std::min(normals.size(), positions.size());
	for (std::size_t v = 0; v < normals.size(); ++v)
		normals[v].setZero();
	for (const Triangle &t : triangles) {
		if (!validTriangle(t, n))
			continue;
		const Eigen::Vector3f &p0 = positions[t[0]];
		const Eigen::Vector3f weighted = (positions[t[1]] - p0).cross(positions[t[2]] - p0);
		for (int k = 0; k < 3; ++k)
			normals[t[k]] += weighted;
	}
	for (Eigen::Vector3f &nv : normals) {
		const float length = nv.norm();
		// Not a tolerance on geometry: any non-zero sum has a direction; only exact zero has none.
		nv = length > 0.0f && std::isfinite(length) ? Eigen::Vector3f(nv / length) : Eigen::Vector3f(0.0f, 0.0f, 1.0f);
	}
}

Status checkMesh(const MeshView &mesh)
{
	const std::size_t v = mesh.positions.size();
	if (!mesh.normals.empty() && mesh.normals.size() != v)
		return invalidArgument("mesh has " + std::to_string(mesh.normals.size()) + " normals for " + std::to_string(v) +
				       " vertices");
	if (!mesh.triangleUvs.empty() && mesh.triangleUvs.size() != mesh.triangles.size())
		return invalidArgument("mesh has " + std::to_string(mesh.triangleUvs.size()) + " UV triangles for " +
				       std::to_string(mesh.triangles.size()) + " triangles");
	for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
		if (!validTriangle(mesh.triangles[t], v))
			return invalidArgument("mesh triangle " + std::to_string(t) + " indexes a vertex outside 0.." +
					       std::to_string(v == 0 ? 0 : v - 1));
		if (!mesh.triangleUvs.empty() && !validTriangle(mesh.triangleUvs[t], mesh.uvs.size()))
			return invalidArgument("mesh triangle " + std::to_string(t) + " indexes a UV outside the " +
					       std::to_string(mesh.uvs.size()) + " UVs");
	}
	return {};
}

Status Rasterizer::configure(int width, int height, const RasterizerSettings &settings)
{
	if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
		return invalidArgument("rasterizer: image size " + std::to_string(width) + "x" + std::to_string(height) +
				       " is not in 1x1.." + std::to_string(kMaxImageSide) + "x" + std::to_string(kMaxImageSide));
	if (!(std::isfinite(settings.nearZ) && settings.nearZ > 0.0f))
		return invalidArgument("rasterizer: near plane " + std::to_string(settings.nearZ) + " must be positive");
	width_ = width;
	height_ = height;
	settings_ = settings;
	return {};
}

void Rasterizer::rasterize(const MeshView &mesh, const Camera &camera, GBuffer &gbuffer) const noexcept
{
	gbuffer.clear();
	const bool sized = gbuffer.width == width_ && gbuffer.height == height_ &&
			   gbuffer.depth.size() == static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
	assert(sized && "G-buffer not resized to the rasterizer's configured size");
	assert((camera.width == 0 || (camera.width == width_ && camera.height == height_)) && "camera size differs from the rasterizer's");
	if (!sized || width_ == 0)
		return;

	const std::size_t vertexCount = mesh.positions.size();
	const bool haveUvs = !mesh.uvs.empty() && mesh.triangleUvs.size() == mesh.triangles.size();
	const bool haveNormals = mesh.normals.size() == vertexCount;
	int drawnX0 = width_, drawnY0 = height_, drawnX1 = -1, drawnY1 = -1;

	for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
		const Triangle &tri = mesh.triangles[t];
		if (!validTriangle(tri, vertexCount))
			continue;
		const Eigen::Vector3f &p0 = mesh.positions[tri[0]];
		const Eigen::Vector3f &p1 = mesh.positions[tri[1]];
		const Eigen::Vector3f &p2 = mesh.positions[tri[2]];
		if (!(p0.z() > settings_.nearZ && p1.z() > settings_.nearZ && p2.z() > settings_.nearZ))
			continue;
		// Back face: the outward normal (p1 − p0) × (p2 − p0) points away from the camera at the
		// origin. Tested in 3D, so it agrees with the screen winding without any snapping error.
		if (settings_.cullBackFaces && (p1 - p0).cross(p2 - p0).dot(p0) >= 0.0f)
			continue;

		SnappedVertex s[3];
		if (!project(p0, camera, s[0]) || !project(p1, camera, s[1]) || !project(p2, camera, s[2]))
			continue;
		const std::int64_t signedArea = edge(s[0], s[1], s[2].x, s[2].y);
		if (signedArea == 0)
			continue;
		// Walk the triangle in the order that gives it positive area; o maps walk slot → vertex.
		const int o[3] = { 0, signedArea > 0 ? 1 : 2, signedArea > 0 ? 2 : 1 };
		const SnappedVertex &a = s[o[0]];
		const SnappedVertex &b = s[o[1]];
		const SnappedVertex &c = s[o[2]];
		const std::int64_t area = signedArea > 0 ? signedArea : -signedArea;

		const int x0 = std::max(ceilPixel(std::min({ a.x, b.x, c.x })), 0);
		const int x1 = std::min(floorPixel(std::max({ a.x, b.x, c.x })), width_ - 1);
		const int y0 = std::max(ceilPixel(std::min({ a.y, b.y, c.y })), 0);
		const int y1 = std::min(floorPixel(std::max({ a.y, b.y, c.y })), height_ - 1);
		if (x0 > x1 || y0 > y1)
			continue;

		// Weight of each walk slot's vertex: the edge function of the opposite edge.
		const std::int64_t biasA = fillBias(b, c), biasB = fillBias(c, a), biasC = fillBias(a, b);
		const std::int64_t stepA = -(c.y - b.y) << kSubpixelBits;
		const std::int64_t stepB = -(a.y - c.y) << kSubpixelBits;
		const std::int64_t stepC = -(b.y - a.y) << kSubpixelBits;
		const float z[3] = { p0.z(), p1.z(), p2.z() };
		const float invZa = 1.0f / z[o[0]], invZb = 1.0f / z[o[1]], invZc = 1.0f / z[o[2]];
		const float areaF = static_cast<float>(area);

		for (int y = y0; y <= y1; ++y) {
			const std::int64_t py = static_cast<std::int64_t>(y) << kSubpixelBits;
			const std::int64_t px = static_cast<std::int64_t>(x0) << kSubpixelBits;
			std::int64_t wa = edge(b, c, px, py), wb = edge(c, a, px, py), wc = edge(a, b, px, py);
			const std::size_t rowStart = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
			for (int x = x0; x <= x1; ++x, wa += stepA, wb += stepB, wc += stepC) {
				if (((wa + biasA) | (wb + biasB) | (wc + biasC)) < 0)
					continue;
				// Screen weights w/area are affine in the image; over z they are affine in 1/z:
				// 1/z = Σ (w_k/area)/z_k and λ_k = (w_k/z_k) / Σ_j (w_j/z_j).
				const float fa = static_cast<float>(wa) * invZa;
				const float fb = static_cast<float>(wb) * invZb;
				const float fc = static_cast<float>(wc) * invZc;
				const float sum = fa + fb + fc;
				const float depth = areaF / sum;
				const std::size_t i = rowStart + static_cast<std::size_t>(x);
				if (!(depth < gbuffer.depth[i]))
					continue;
				gbuffer.depth[i] = depth;
				gbuffer.triangleId[i] = static_cast<int>(t);
				Eigen::Vector3f &lambda = gbuffer.barycentric[i];
				const float inv = 1.0f / sum;
				lambda[o[0]] = fa * inv;
				lambda[o[1]] = fb * inv;
				lambda[o[2]] = fc * inv;
			}
		}
		drawnX0 = std::min(drawnX0, x0);
		drawnX1 = std::max(drawnX1, x1);
		drawnY0 = std::min(drawnY0, y0);
		drawnY1 = std::max(drawnY1, y1);
	}

	// Attributes once per visible pixel rather than once per depth-test win.
	for (int y = drawnY0; y <= drawnY1; ++y) {
		for (int x = drawnX0; x <= drawnX1; ++x) {
			const std::size_t i = gbuffer.index(x, y);
			const int t = gbuffer.triangleId[i];
			if (t < 0)
				continue;
			const Eigen::Vector3f &lambda = gbuffer.barycentric[i];
			const Triangle &tri = mesh.triangles[t];
			if (haveUvs) {
				const Triangle &tuv = mesh.triangleUvs[t];
				if (validTriangle(tuv, mesh.uvs.size()))
					gbuffer.uv[i] =
						lambda[0] * mesh.uvs[tuv[0]] + lambda[1] * mesh.uvs[tuv[1]] + lambda[2] * mesh.uvs[tuv[2]];
				else
					gbuffer.uv[i].setZero();
			} else {
				gbuffer.uv[i].setZero();
			}
			Eigen::Vector3f n;
			if (haveNormals)
				n = lambda[0] * mesh.normals[tri[0]] + lambda[1] * mesh.normals[tri[1]] + lambda[2] * mesh.normals[tri[2]];
			else
				n = (mesh.positions[tri[1]] - mesh.positions[tri[0]])
					    .cross(mesh.positions[tri[2]] - mesh.positions[tri[0]]);
			const float length = n.norm();
			gbuffer.normal[i] = length > 0.0f ? Eigen::Vector3f(n / length) : Eigen::Vector3f(0.0f, 0.0f, -1.0f);
		}
	}
}

} // namespace moodcam::render
