// The face's appearance for re-rendering: Lambertian albedo in the model's UV space and
// second-order SH lighting, estimated once from the first frames by analysis-by-synthesis.
//
// Image formation (paper Eq. 2): I(x, y) = lᵀ ρ(x, y) Y(n(x, y)), per colour channel, with ρ the
// albedo at the pixel's UV, n its unit normal, Y(n) [9] the shading basis shShadingBasis() and
// l [9] that channel's column of the lighting [9×3]. Pixel values are the frame's 8-bit values
// divided by 255 and treated as linear light (no sRGB decoding): the estimate only has to
// reproduce the frame, and the same convention is used when rendering back.
#pragma once

#include "core/base/image.hpp"
#include "core/base/status.hpp"
#include "core/render/rasterizer.hpp"
#include "core/render/spherical_harmonics.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <vector>

namespace moodcam::fit {

struct Appearance {
	int textureSize = 0;
	// textureSize × textureSize texels × RGB, row-major. Row 0 is the top of the texture (v = 1)
	// and texel (i, j) is centred on u = (i + ½)/size, v = 1 − (j + ½)/size, as the texture would
	// be stored as an image. Values are ≥ 0 and near 0..1 (not clamped above: see the gauge in solve()).
	std::vector<float> albedo;
	render::ShLighting lighting = render::ShLighting::Zero();
	bool valid = false;

	Eigen::Vector3f texel(int i, int j) const noexcept
	{
		const float *p = &albedo[3 * (static_cast<std::size_t>(j) * static_cast<std::size_t>(textureSize) + i)];
		return { p[0], p[1], p[2] };
	}
	// Bilinear between texel centres, clamped to the edge texels; uv in [0, 1]², v up. Black for an
	// empty texture.
	Eigen::Vector3f albedoAt(const Eigen::Vector2f &uv) const noexcept;
};

struct AppearanceSettings {
	int textureSize = 256; // texels per side, 4..4096
	int maxFrames = 4; // addFrame() refuses more
	// Alternations of lighting and albedo. A few reproduce the frames; separating lighting from
	// albedo across head poses converges more slowly (tens of iterations).
	int iterations = 6;
	int albedoSweeps = 4; // refinement sweeps of the albedo least squares per iteration
	// Ridge on the eight non-constant lighting coefficients, relative to the mean diagonal of the
	// normal equations: lighting the observed normals cannot tell from albedo (one view, or a head
	// that only turns about one axis) stays weak instead of arbitrary. 0 for an unbiased fit.
	float lightingRegularisation = 1e-4f;
	// Leave out covered pixels next to an uncovered one: in a camera frame they mix face and
	// background.
	bool skipBorderPixels = true;
};

// Collects (colour, UV, normal) for the covered pixels of a few frames, then fits albedo and
// lighting to all of them. Runs once at start-up, not per frame: addFrame() and solve() allocate.
class AppearanceEstimator
{
public:
	[[nodiscard]] Status configure(const AppearanceSettings &settings);
	// Forgets the frames added so far; keeps the settings.
	void reset() noexcept;

	// bgrFrame: the camera frame (Bgr888) the gbuffer was rasterized for, of the same size. Every
	// covered pixel (less the outline with skipBorderPixels) becomes an observation. Refuses a frame of the wrong shape, a G-buffer
	// that covers nothing, and frames beyond maxFrames.
	[[nodiscard]] Status addFrame(const ImageView &bgrFrame, const render::GBuffer &gbuffer);

	// Alternates, starting from a constant albedo (the mean observed colour):
	//  (a) lighting: per channel c, l_c = argmin Σ_o (I_o,c − ρ_o,c Y(n_o)ᵀ l_c)² + ridge, a 9×9
	//      linear least-squares problem over all observations o;
	//  (b) albedo: per texel, the least squares fit to I_o,c ≈ s_o,c Σ_k w_o,k ρ_k,c, with s the
	//      shading and w the bilinear weights of o's UV: first the weighted mean
	//      ρ_k = Σ_o w_o,k s_o I_o / Σ_o w_o,k s_o², then albedoSweeps preconditioned residual
	//      sweeps that undo the blur of splatting. Texels no observation reaches are filled by
	//      push-pull from their neighbours, so the texture has no holes.
	// Gauge: ρ·k with l/k renders the same for any k > 0 per channel. It is fixed by making the
	// constant term of every channel's shading 1 (L_00 = √4π): the lighting carries only the
	// variation with the normal, the albedo the colour and brightness.
	[[nodiscard]] Result<Appearance> solve() const;

	int frames() const noexcept { return frames_; }
	std::size_t observations() const noexcept { return colour_.size(); }

private:
	// Four bilinear texel taps of one UV.
	struct Taps {
		std::array<int, 4> texel;
		std::array<float, 4> weight;
	};

	AppearanceSettings settings_;
	bool configured_ = false;
	int frames_ = 0;
	std::vector<Eigen::Vector3f> colour_; // [O] RGB 0..1
	std::vector<render::ShVector> basis_; // [O] Y(n)
	std::vector<Taps> taps_; // [O]
};

// Writes ρ(uv) ⊙ shade(lighting, n) (clamped to 0..255) into the covered pixels of bgrOut, which
// must be Bgr888 and the G-buffer's size; other pixels are left as they are. Allocates nothing.
void renderShaded(const render::GBuffer &gbuffer, const Appearance &appearance, ImageView bgrOut) noexcept;

} // namespace moodcam::fit
