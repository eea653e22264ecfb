// What a compositor gets per frame (paper §5.2), and the interface the CPU and GLES compositors share.
//
// The composition, the same in every implementation (the CPU one is the reference):
//  1. Face layer. The target mesh (v*, the tracked pose) is rasterized with a depth test. A covered
//     pixel p on triangle t with perspective-correct barycentrics λ [3] takes
//         C(p) = S(q) + ρ(uv) ⊙ (shade(n*) − shade(n)),
//     q = project(Σ λ_i P_i) the same surface point on the source mesh (v, same pose), S the source
//     frame sampled bilinearly at q, n* and n the interpolated, renormalised target and source
//     normals, ρ the albedo at the interpolated UV and shade() the SH shading of paper Eq. 2. So the
//     skin keeps the frame's own detail, moved with the expression, and its shading follows the new
//     normals; with v* = v the layer is the frame itself.
//  2. Mouth and eye layers, where the face layer leaves a pixel uncovered inside a hole of the
//     mesh: for each hole loop (the inner-lip boundary, then the eye openings' boundaries), a fan of
//     triangles (c, m_k, m_k+1) over the loop and its centre c, projected with v* (target) and with
//     v (source). A pixel with affine barycentrics β in a target triangle takes C(p) = S(Σ β_i s_i),
//     s the source points: the source mouth interior warped to the new lip contour, the source eye
//     to the new lids. Where fans overlap, the first drawn (mouth, then eyes, then by k) wins.
//  3. Everything else — hair, background — keeps the source: mask M = 0.
//  4. Laplacian pyramid blend (Burt & Adelson) of the difference D = C − S under the mask M (1 on
//     the face, mouth and eye layers): G_0 = (D, M), G_l+1 = 2×2 box average of G_l,
//     R_L−1 = M_L−1 ⊙ D_L−1, R_l = M_l ⊙ (D_l − up(D_l+1)) + up(R_l+1), up() bilinear ×2 with pixel
//     centres at half-integers and edges clamped. Output clamp(S + fade·R_0) in 8 bits, rounded.
//     Only `region` changes; it is padded so the blend fades out inside it.
// Pixel (x, y) of the frame has its centre at (x, y) (render::Camera's convention).
#pragma once

#include "core/base/image.hpp"
#include "core/base/status.hpp"
#include "core/fit/appearance.hpp"
#include "core/render/mesh.hpp"

#include <Eigen/Core>

#include <array>
#include <span>

namespace moodcam::composite {

// A rectangle of frame pixels [x, x + width) × [y, y + height).
struct PixelRect {
	int x = 0;
	int y = 0;
	int width = 0;
	int height = 0;

	bool empty() const noexcept { return width <= 0 || height <= 0; }
};

// Holes of the face mesh the compositor fills from the source: the mouth and two eyes.
inline constexpr int kMaxHoles = 3;

struct CompositorSettings {
	int width = 0; // frame size
	int height = 0;
	// Levels of the Laplacian pyramid, 1..8. Region sides are multiples of 2^(levels − 1), so
	// every level halves exactly; the blend reaches about 2^levels pixels across the mask's edge.
	int levels = 5;
};

// One frame's face as the compositor draws it. Everything is borrowed for the call.
struct FaceLayers {
	// Camera space (x right, y down, z forward), one per model vertex: the target mesh (v*) and the
	// source mesh (the tracked v), both in the tracked pose.
	std::span<const Eigen::Vector3f> targetPositions;
	std::span<const Eigen::Vector3f> targetNormals;
	std::span<const Eigen::Vector3f> sourcePositions;
	std::span<const Eigen::Vector3f> sourceNormals;
	// The model's topology, the same every frame.
	std::span<const render::Triangle> triangles;
	std::span<const render::Triangle> triangleUvs;
	std::span<const Eigen::Vector2f> uvs;
	// Vertex indices of the hole loops, each in order around it: the inner lips first, then the
	// eyes (empty when the mesh has no eye openings).
	std::array<std::span<const int>, kMaxHoles> holes;
	render::Camera camera; // full-frame pinhole camera of the fit
	const fit::Appearance *appearance = nullptr; // valid albedo (RGB) and lighting
	// Changes when the appearance's contents change (a new person): compositors that copy it
	// (textures) copy it again.
	unsigned appearanceGeneration = 0;
	PixelRect region; // inside the frame, sides multiples of 2^(levels − 1)
	float fade = 1.0f; // 0..1: how much of the composition goes out (cross-fades)
};

class Compositor
{
public:
	virtual ~Compositor() = default;
	virtual const char *name() const noexcept = 0;
	// Sizes everything for frames of this size; may allocate and fail.
	[[nodiscard]] virtual Status configure(const CompositorSettings &settings) = 0;
	// frame: the source frame, Bgr888, the configured size; its pixels inside layers.region are
	// replaced by the composition. False (and the frame untouched) when it cannot compose this
	// frame; lastError() says why. No heap on the per-frame path.
	virtual bool compose(const FaceLayers &layers, ImageView frame) noexcept = 0;
	virtual const char *lastError() const noexcept = 0;
};

} // namespace moodcam::composite
