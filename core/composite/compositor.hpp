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
//  2b. Where the target opens the mouth wider than the source, the source has nothing to show
//     there but stretched lips: the mouth's lining (the mesh between the inner lips and the hole)
//     and fan mix in a drawn interior, C(p) = (1 − a)·C(p) + a·I(p), a = amount·w(p)·inside(p)
//     (MouthInterior below).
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

#include <algorithm>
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

// The drawn inside of an opened mouth, in frame pixels: a dark cavity between the target's inner
// lips, the upper teeth under the upper lip and the lower teeth over the lower lip. Mouth frame:
// u along the inner corners (landmark 60 at u = 0, towards 64), v at right angles, down the face
// (the frame's y turned with the axis). Each lip is a polyline of kMouthLipPoints (u, v) corner to corner, u increasing.
inline constexpr int kMouthLipPoints = 5;
inline std::array<Eigen::Vector2f, kMouthLipPoints> zeroLip() noexcept
{
	std::array<Eigen::Vector2f, kMouthLipPoints> lip;
	lip.fill(Eigen::Vector2f::Zero());
	return lip;
}
struct MouthInterior {
	float amount = 0.0f; // 0..1: how much the drawn interior replaces the warped source
	Eigen::Vector2f origin = Eigen::Vector2f::Zero(); // landmark 60, frame pixels
	Eigen::Vector2f axis = Eigen::Vector2f::UnitX(); // unit, landmark 60 towards 64
	// Inner lips, mouth frame. Eigen leaves a vector's value unset; these start at zero.
	std::array<Eigen::Vector2f, kMouthLipPoints> upper = zeroLip(), lower = zeroLip();
	float upperTeeth = 0.0f; // px below the upper lip that the upper teeth show
	float lowerTeeth = 0.0f; // px above the lower lip that the lower teeth show
	Eigen::Vector3f teeth = Eigen::Vector3f::Zero(); // B, G, R in 0..1
	Eigen::Vector3f cavity = Eigen::Vector3f::Zero();
	Eigen::Vector3f tongue = Eigen::Vector3f::Zero();
};

// The lip's v at u: a smooth curve through its points (cubic Hermite, the slope at each point
// that of its neighbours' chord), clamped to its ends. Lips are curves; straight pieces between
// five points read as a drawn polygon.
inline float lipHeightAt(const std::array<Eigen::Vector2f, kMouthLipPoints> &lip, float u) noexcept
{
	if (u <= lip[0].x())
		return lip[0].y();
	const auto slope = [&](int i) {
		const int a = i > 0 ? i - 1 : 0, b = i < kMouthLipPoints - 1 ? i + 1 : kMouthLipPoints - 1;
		const float du = lip[b].x() - lip[a].x();
		return du > 1e-6f ? (lip[b].y() - lip[a].y()) / du : 0.0f;
	};
	for (int i = 1; i < kMouthLipPoints; ++i)
		if (u <= lip[i].x()) {
			const float span = lip[i].x() - lip[i - 1].x();
			if (!(span > 1e-6f))
				return lip[i].y();
			const float t = (u - lip[i - 1].x()) / span, t2 = t * t, t3 = t2 * t;
			return (2.0f * t3 - 3.0f * t2 + 1.0f) * lip[i - 1].y() + (t3 - 2.0f * t2 + t) * span * slope(i - 1) +
			       (3.0f * t2 - 2.0f * t3) * lip[i].y() + (t3 - t2) * span * slope(i);
		}
	return lip[kMouthLipPoints - 1].y();
}

// The drawn interior at frame pixel p: (B, G, R) in 0..1 and how much of p lies between the lips
// (0..1, soft over kMouthEdgePx). The cavity is lit near the lips and dark deep inside and towards
// the corners, with the tongue's back low in the middle; the upper teeth darken towards the lip, in
// its shadow. The GLES compositor's kMouthInterior is the same function in GLSL.
inline constexpr float kMouthEdgePx = 1.5f;
inline Eigen::Vector4f mouthInteriorAt(const MouthInterior &m, const Eigen::Vector2f &p) noexcept
{
	const auto unit = [](float x) { return x < 0.0f ? 0.0f : x > 1.0f ? 1.0f : x; };
	const auto smooth = [&](float x) {
		x = unit(x);
		return x * x * (3.0f - 2.0f * x);
	};
	const Eigen::Vector2f d = p - m.origin;
	const float u = d.dot(m.axis), v = m.axis.x() * d.y() - m.axis.y() * d.x();
	const float top = lipHeightAt(m.upper, u), bottom = lipHeightAt(m.lower, u);
	const float below = v - top, above = bottom - v;
	const float inside = unit(below / kMouthEdgePx + 0.5f) * unit(above / kMouthEdgePx + 0.5f);
	// The teeth end before the corners, where the cheeks hide them: full a third of the width in.
	const float width = m.upper[kMouthLipPoints - 1].x();
	const float side = width > 0.0f ? unit(2.0f * std::min(u, width - u) / width) : 0.0f; // 0 at a corner, 1 mid-mouth
	const float reach = unit(1.5f * side);
	const float upperTeeth = reach * m.upperTeeth, lowerTeeth = reach * m.lowerTeeth;
	const float upperTooth = unit(upperTeeth - below + 0.5f), lowerTooth = unit(lowerTeeth - above + 0.5f);
	const float shadow = 0.7f + 0.3f * unit(upperTeeth > 0.0f ? 2.0f * below / upperTeeth : 0.0f);
	const float t = unit(upperTooth + lowerTooth);
	// Depth: 0 at the lips, 1 half the opening in; the teeth's edge is already in their shadow.
	const float gap = std::max(bottom - top, 1.0f);
	const float depth = smooth(std::min(below, above) / (0.5f * gap));
	const float light = (1.0f - 0.55f * depth) * (0.55f + 0.45f * side);
	// The tongue: a low mound in the middle of the lower half, a little lighter and redder.
	const float tongue = smooth(2.0f * side - 0.6f) * smooth((0.45f * gap - (above - lowerTeeth)) / (0.15f * gap));
	const Eigen::Vector3f cavity = (1.6f * light) * m.cavity + tongue * (0.35f * light) * m.tongue;
	const Eigen::Vector3f rgb = cavity + t * ((upperTooth >= lowerTooth ? shadow : 1.0f) * m.teeth - cavity);
	return { rgb.x(), rgb.y(), rgb.z(), inside };
}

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
	// One per model vertex: 1 on the mouth's lining (between the inner lips and holes[0]), fading to 0
	// at the inner lips; 0 off it.
	std::span<const float> mouthLining;
	MouthInterior mouth;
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
