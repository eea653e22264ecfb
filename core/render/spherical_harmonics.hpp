// Second-order real spherical harmonics and the Lambertian shading they give (Ramamoorthi and
// Hanrahan 2001, Basri and Jacobs 2003): nine coefficients per colour describe distant lighting.
#pragma once

#include <Eigen/Core>

namespace moodcam::render {

inline constexpr int kNumShCoefficients = 9;

// Lighting: column c (R, G, B) holds the radiance coefficients L_lm of the distant environment,
// L(ω) ≈ Σ_k L_k Y_k(ω), in the order of shBasis(). Directions are in camera space (x right,
// y down, z forward), so a light behind the camera, shining along +z, has a negative L_1,0.
using ShLighting = Eigen::Matrix<float, kNumShCoefficients, 3>;
using ShVector = Eigen::Matrix<float, kNumShCoefficients, 1>;

// Normalisation constants of the orthonormal real SH Y_lm: √(1/4π), √(3/4π), √(15/4π), √(5/16π),
// √(15/16π).
inline constexpr float kShY00 = 0.282094792f;
inline constexpr float kShY1 = 0.488602512f;
inline constexpr float kShY2 = 1.092548431f;
inline constexpr float kShY20 = 0.315391565f;
inline constexpr float kShY22 = 0.546274215f;

// Clamped-cosine convolution, divided by π: Â_l/π with Â_0 = π, Â_1 = 2π/3, Â_2 = π/4. It turns
// radiance coefficients into the reflected radiance of a white Lambertian surface, E(n)/π.
inline constexpr float kShLambert0 = 1.0f;
inline constexpr float kShLambert1 = 2.0f / 3.0f;
inline constexpr float kShLambert2 = 0.25f;

// Orthonormal real SH up to l = 2 at unit direction d = (x, y, z), ∫_S² Y_i Y_j dω = δ_ij:
// [Y00, Y1−1, Y10, Y11, Y2−2, Y2−1, Y20, Y21, Y22] =
// [c0, c1·y, c1·z, c1·x, c2·xy, c2·yz, c20·(3z² − 1), c2·xz, c22·(x² − y²)].
inline ShVector shBasis(const Eigen::Vector3f &d) noexcept
{
	const float x = d.x(), y = d.y(), z = d.z();
	ShVector b;
	b << kShY00, kShY1 * y, kShY1 * z, kShY1 * x, kShY2 * x * y, kShY2 * y * z, kShY20 * (3.0f * z * z - 1.0f), kShY2 * x * z,
		kShY22 * (x * x - y * y);
	return b;
}

// The shading basis Y(n) of paper Eq. 2, I = lᵀ ρ Y(n): shBasis(n) with band l scaled by Â_l/π, so
// that for radiance coefficients L (a column of ShLighting)
//   Lᵀ shShadingBasis(n) = (1/π) ∫_S² L(ω) max(n·ω, 0) dω = E(n)/π,
// exactly when L has no energy above l = 2, and closely for any lighting since the clamped cosine
// has little energy above l = 2 (R & H §3).
// Uniform radiance 1 (L_00 = √4π) shades every normal with 1. n [3] unit normal.
inline ShVector shShadingBasis(const Eigen::Vector3f &n) noexcept
{
	ShVector b = shBasis(n);
	b.segment<3>(1) *= kShLambert1;
	b.tail<5>() *= kShLambert2;
	return b;
}

// Shading of unit normal n under lighting, per colour: Σ_k L_k,c (Â_l/π) Y_k(n). A surface of
// albedo ρ (RGB) then shows ρ ⊙ shade(lighting, n).
inline Eigen::Vector3f shade(const ShLighting &lighting, const Eigen::Vector3f &n) noexcept
{
	return lighting.transpose() * shShadingBasis(n);
}

} // namespace moodcam::render
