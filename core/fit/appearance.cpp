// Albedo and SH lighting by alternating least squares over the covered pixels of a few frames.
#include "core/fit/appearance.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <string>

namespace moodcam::fit {

namespace {

constexpr int kMinTextureSize = 4;
constexpr int kMaxTextureSize = 4096;
constexpr int kMaxFramesLimit = 64;
constexpr int kMaxIterations = 100;
constexpr float kSqrt4Pi = 3.544907702f; // L_00 of uniform unit radiance: the gauge's constant light
// Added to a texel's Σ w s² (shading² units, shading ≈ 1): keeps a texel seen only in deep shadow
// from dividing by nearly nothing, and is far below the weight of one properly lit observation.
constexpr float kAlbedoDamping = 1e-4f;
// Observations per float block of the lighting normal equations before they are added in double.
constexpr std::size_t kLightingBlock = 512;
const char *const kChannelNames[3] = { "red", "green", "blue" };

// Bilinear taps of uv in a size × size texture with row 0 at v = 1 and texel centres at half
// integers; outside the centres the edge texels are repeated. The one definition both the
// estimator's splatting and Appearance::albedoAt() use, so they agree to the last bit.
void bilinearTaps(const Eigen::Vector2f &uv, int size, std::array<int, 4> &texel, std::array<float, 4> &weight) noexcept
{
	const float last = static_cast<float>(size - 1);
	float tx = uv.x() * static_cast<float>(size) - 0.5f;
	float ty = (1.0f - uv.y()) * static_cast<float>(size) - 0.5f;
	tx = std::isfinite(tx) ? std::clamp(tx, 0.0f, last) : 0.0f;
	ty = std::isfinite(ty) ? std::clamp(ty, 0.0f, last) : 0.0f;
	const int x0 = std::min(static_cast<int>(tx), size - 2);
	const int y0 = std::min(static_cast<int>(ty), size - 2);
	const float fx = tx - static_cast<float>(x0);
	const float fy = ty - static_cast<float>(y0);
	const int i00 = y0 * size + x0;
	texel = { i00, i00 + 1, i00 + size, i00 + size + 1 };
	weight = { (1.0f - fx) * (1.0f - fy), fx * (1.0f - fy), (1.0f - fx) * fy, fx * fy };
}

Eigen::Map<Eigen::Vector3f> texelRef(std::vector<float> &albedo, int k) noexcept
{
	return Eigen::Map<Eigen::Vector3f>(&albedo[3 * static_cast<std::size_t>(k)]);
}

// Push-pull hole filling (Gortler et al., The Lumigraph, 1996): average the known texels down a
// pyramid of halved resolution (weights capped at 1), then walk back up, blending each texel with
// the bilinearly upsampled coarser level by (1 − its weight). Known texels (weight 1) keep their
// values; a hole gets the smooth average of the nearest known texels at whatever scale reaches them.
// albedo [size² × 3] in/out, known [size²] 1 or 0.
void fillHoles(std::vector<float> &albedo, const std::vector<float> &known, int size)
{
	struct Level {
		int size;
		std::vector<Eigen::Vector3f> value;
		std::vector<float> weight;
	};
	std::vector<Level> levels;
	levels.push_back({ size, std::vector<Eigen::Vector3f>(static_cast<std::size_t>(size) * size), known });
	for (int k = 0; k < size * size; ++k)
		levels[0].value[k] = texelRef(albedo, k);
	while (levels.back().size > 1) {
		const Level &fine = levels.back();
		Level coarse { (fine.size + 1) / 2, {}, {} };
		coarse.value.assign(static_cast<std::size_t>(coarse.size) * coarse.size, Eigen::Vector3f::Zero());
		coarse.weight.assign(static_cast<std::size_t>(coarse.size) * coarse.size, 0.0f);
		for (int j = 0; j < coarse.size; ++j) {
			for (int i = 0; i < coarse.size; ++i) {
				Eigen::Vector3f sum = Eigen::Vector3f::Zero();
				float w = 0.0f;
				for (int dj = 0; dj < 2; ++dj) {
					for (int di = 0; di < 2; ++di) {
						const int fi = 2 * i + di, fj = 2 * j + dj;
						if (fi >= fine.size || fj >= fine.size)
							continue;
						const std::size_t f = static_cast<std::size_t>(fj) * fine.size + fi;
						sum += fine.weight[f] * fine.value[f];
						w += fine.weight[f];
					}
				}
				const std::size_t c = static_cast<std::size_t>(j) * coarse.size + i;
				coarse.value[c] = w > 0.0f ? Eigen::Vector3f(sum / w) : Eigen::Vector3f::Zero();
				coarse.weight[c] = std::min(w, 1.0f);
			}
		}
		levels.push_back(std::move(coarse));
	}
	for (std::size_t l = levels.size() - 1; l-- > 0;) {
		Level &fine = levels[l];
		const Level &coarse = levels[l + 1];
		const float last = static_cast<float>(coarse.size - 1);
		for (int j = 0; j < fine.size; ++j) {
			for (int i = 0; i < fine.size; ++i) {
				const std::size_t f = static_cast<std::size_t>(j) * fine.size + i;
				if (fine.weight[f] >= 1.0f)
					continue;
				// Fine texel centre in coarse texel-centre coordinates.
				const float cx = std::clamp((static_cast<float>(i) + 0.5f) * 0.5f - 0.5f, 0.0f, last);
				const float cy = std::clamp((static_cast<float>(j) + 0.5f) * 0.5f - 0.5f, 0.0f, last);
				const int x0 = static_cast<int>(cx), y0 = static_cast<int>(cy);
				const int x1 = std::min(x0 + 1, coarse.size - 1), y1 = std::min(y0 + 1, coarse.size - 1);
				const float fx = cx - static_cast<float>(x0), fy = cy - static_cast<float>(y0);
				const auto at = [&](int x, int y) { return coarse.value[static_cast<std::size_t>(y) * coarse.size + x]; };
				const Eigen::Vector3f up = (1.0f - fy) * ((1.0f - fx) * at(x0, y0) + fx * at(x1, y0)) +
							   fy * ((1.0f - fx) * at(x0, y1) + fx * at(x1, y1));
				fine.value[f] = fine.weight[f] * fine.value[f] + (1.0f - fine.weight[f]) * up;
			}
		}
	}
	for (int k = 0; k < size * size; ++k)
		if (known[k] < 1.0f)
			texelRef(albedo, k) = levels[0].value[k];
}

std::uint8_t toByte(float v) noexcept
{
	const float scaled = v * 255.0f + 0.5f;
	return scaled > 0.0f ? static_cast<std::uint8_t>(std::min(scaled, 255.0f)) : 0; // NaN → 0
}

} // namespace

Eigen::Vector3f Appearance::albedoAt(const Eigen::Vector2f &uv) const noexcept
{
	if (textureSize < 2 || albedo.size() != 3 * static_cast<std::size_t>(textureSize) * static_cast<std::size_t>(textureSize))
		return Eigen::Vector3f::Zero();
	std::array<int, 4> texel;
	std::array<float, 4> weight;
	bilinearTaps(uv, textureSize, texel, weight);
	Eigen::Vector3f a = Eigen::Vector3f::Zero();
	for (int t = 0; t < 4; ++t) {
		const float *p = &albedo[3 * static_cast<std::size_t>(texel[t])];
		a += weight[t] * Eigen::Vector3f(p[0], p[1], p[2]);
	}
	return a;
}

Status AppearanceEstimator::configure(const AppearanceSettings &settings)
{
	if (settings.textureSize < kMinTextureSize || settings.textureSize > kMaxTextureSize)
		return invalidArgument("appearance: texture size " + std::to_string(settings.textureSize) + " is not in " +
				       std::to_string(kMinTextureSize) + ".." + std::to_string(kMaxTextureSize));
	if (settings.maxFrames < 1 || settings.maxFrames > kMaxFramesLimit)
		return invalidArgument("appearance: " + std::to_string(settings.maxFrames) + " frames, must be 1.." +
				       std::to_string(kMaxFramesLimit));
	if (settings.iterations < 1 || settings.iterations > kMaxIterations)
		return invalidArgument("appearance: " + std::to_string(settings.iterations) + " iterations, must be 1.." +
				       std::to_string(kMaxIterations));
	if (settings.albedoSweeps < 0 || settings.albedoSweeps > kMaxIterations)
		return invalidArgument("appearance: " + std::to_string(settings.albedoSweeps) + " albedo sweeps, must be 0.." +
				       std::to_string(kMaxIterations));
	if (!(std::isfinite(settings.lightingRegularisation) && settings.lightingRegularisation >= 0.0f))
		return invalidArgument("appearance: lighting regularisation " + std::to_string(settings.lightingRegularisation) +
				       " must be finite and non-negative");
	settings_ = settings;
	configured_ = true;
	reset();
	return {};
}

void AppearanceEstimator::reset() noexcept
{
	frames_ = 0;
	colour_.clear();
	basis_.clear();
	taps_.clear();
}

Status AppearanceEstimator::addFrame(const ImageView &bgrFrame, const render::GBuffer &gbuffer)
{
	if (!configured_)
		return invalidArgument("appearance: configure() before addFrame()");
	if (frames_ >= settings_.maxFrames)
		return invalidArgument("appearance: already " + std::to_string(frames_) + " frames, the configured maximum");
	if (bgrFrame.empty())
		return invalidArgument("appearance: empty frame");
	if (bgrFrame.format != PixelFormat::Bgr888)
		return invalidArgument(std::string("appearance: frame is ") + pixelFormatName(bgrFrame.format) + ", needs bgr888");
	const std::size_t pixels = static_cast<std::size_t>(gbuffer.width) * static_cast<std::size_t>(std::max(gbuffer.height, 0));
	if (gbuffer.triangleId.size() != pixels || gbuffer.uv.size() != pixels || gbuffer.normal.size() != pixels)
		return invalidArgument("appearance: G-buffer of " + std::to_string(gbuffer.width) + "x" + std::to_string(gbuffer.height) +
				       " is not allocated to its size");
	if (bgrFrame.width != gbuffer.width || bgrFrame.height != gbuffer.height)
		return invalidArgument("appearance: frame " + std::to_string(bgrFrame.width) + "x" + std::to_string(bgrFrame.height) +
				       " does not match the G-buffer " + std::to_string(gbuffer.width) + "x" +
				       std::to_string(gbuffer.height));

	const std::size_t before = colour_.size();
	const std::size_t covered =
		static_cast<std::size_t>(std::count_if(gbuffer.triangleId.begin(), gbuffer.triangleId.end(), [](int t) { return t >= 0; }));
	// Room for the frames still to come too, guessing they show the face as large as this one.
	const std::size_t expected = before + covered * static_cast<std::size_t>(settings_.maxFrames - frames_);
	if (colour_.capacity() < before + covered) {
		colour_.reserve(expected);
		basis_.reserve(expected);
		taps_.reserve(expected);
	}
	const int w = gbuffer.width, h = gbuffer.height;
	const auto coveredAt = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && gbuffer.covered(x, y); };
	for (int y = 0; y < h; ++y) {
		const std::uint8_t *row = bgrFrame.row(0, y);
		for (int x = 0; x < w; ++x) {
			const std::size_t i = gbuffer.index(x, y);
			if (!gbuffer.covered(i))
				continue;
			if (settings_.skipBorderPixels &&
			    !(coveredAt(x - 1, y) && coveredAt(x + 1, y) && coveredAt(x, y - 1) && coveredAt(x, y + 1)))
				continue;
			const Eigen::Vector3f &n = gbuffer.normal[i];
			const Eigen::Vector2f &uv = gbuffer.uv[i];
			if (!n.allFinite() || !uv.allFinite())
				continue;
			const std::uint8_t *bgr = row + 3 * x;
			colour_.emplace_back(bgr[2] / 255.0f, bgr[1] / 255.0f, bgr[0] / 255.0f);
			basis_.push_back(render::shShadingBasis(n));
			Taps taps;
			bilinearTaps(uv, settings_.textureSize, taps.texel, taps.weight);
			taps_.push_back(taps);
		}
	}
	if (colour_.size() == before)
		return invalidArgument("appearance: the G-buffer of " + std::to_string(w) + "x" + std::to_string(h) +
				       " covers no usable pixel");
	++frames_;
	return {};
}

Result<Appearance> AppearanceEstimator::solve() const
{
	if (!configured_)
		return invalidArgument("appearance: configure() before solve()");
	if (colour_.empty())
		return invalidArgument("appearance: no observations; addFrame() first");

	const std::size_t count = colour_.size();
	const int size = settings_.textureSize;
	const std::size_t texels = static_cast<std::size_t>(size) * static_cast<std::size_t>(size);

	Eigen::Vector3d meanColour = Eigen::Vector3d::Zero();
	for (const Eigen::Vector3f &c : colour_)
		meanColour += c.cast<double>();
	meanColour /= static_cast<double>(count);

	Appearance out;
	out.textureSize = size;
	out.albedo.resize(3 * texels);
	for (std::size_t k = 0; k < texels; ++k)
		texelRef(out.albedo, static_cast<int>(k)) = meanColour.cast<float>();

	// Which texels any observation reaches (bilinear weight > 0): the rest are holes to fill.
	std::vector<float> known(texels, 0.0f);
	for (const Taps &t : taps_)
		for (int q = 0; q < 4; ++q)
			if (t.weight[q] > 0.0f)
				known[t.texel[q]] = 1.0f;

	std::vector<Eigen::Vector3f> sampled(count), shading(count), gradient(texels), diagonal(texels);
	const auto sampleAlbedo = [&](const Taps &t) {
		Eigen::Vector3f a = Eigen::Vector3f::Zero();
		for (int q = 0; q < 4; ++q)
			a += t.weight[q] * texelRef(out.albedo, t.texel[q]);
		return a;
	};

	for (int iteration = 0; iteration < settings_.iterations; ++iteration) {
		// (a) Lighting. Normal equations per channel: Σ ρ_c² Y Yᵀ l_c = Σ ρ_c I_c Y; summed in
		// float over short blocks and in double across them, to stay exact over ~10⁵ pixels.
		Eigen::Matrix<double, 9, 9> normal[3];
		Eigen::Matrix<double, 9, 1> rhs[3];
		for (int c = 0; c < 3; ++c) {
			normal[c].setZero();
			rhs[c].setZero();
		}
		for (std::size_t start = 0; start < count; start += kLightingBlock) {
			Eigen::Matrix<float, 9, 9> blockNormal[3];
			render::ShVector blockRhs[3];
			for (int c = 0; c < 3; ++c) {
				blockNormal[c].setZero();
				blockRhs[c].setZero();
			}
			const std::size_t end = std::min(count, start + kLightingBlock);
			for (std::size_t o = start; o < end; ++o) {
				const render::ShVector &y = basis_[o];
				const Eigen::Matrix<float, 9, 9> outer = y * y.transpose();
				const Eigen::Vector3f a = sampleAlbedo(taps_[o]);
				for (int c = 0; c < 3; ++c) {
					blockNormal[c] += (a[c] * a[c]) * outer;
					blockRhs[c] += (a[c] * colour_[o][c]) * y;
				}
			}
			for (int c = 0; c < 3; ++c) {
				normal[c] += blockNormal[c].cast<double>();
				rhs[c] += blockRhs[c].cast<double>();
			}
		}
		for (int c = 0; c < 3; ++c) {
			const double ridge = settings_.lightingRegularisation * normal[c].trace() / 9.0;
			if (!(normal[c](0, 0) > 0.0)) {
				// A channel the albedo has gone black in (a frame without any blue, say):
				// nothing to fit; constant light keeps the gauge and the albedo stays 0.
				out.lighting.col(c).setZero();
				out.lighting(0, c) = kSqrt4Pi;
				continue;
			}
			for (int k = 1; k < 9; ++k)
				normal[c](k, k) += ridge;
			const Eigen::Matrix<double, 9, 1> l = normal[c].ldlt().solve(rhs[c]);
			if (!l.allFinite())
				return internalError(std::string("appearance: the ") + kChannelNames[c] + " lighting fit did not converge");
			// Gauge: scale the light so L_00 = √4π (constant shading 1) and the albedo inversely.
			if (!(l[0] > 1e-9))
				return invalidArgument(std::string("appearance: the ") + kChannelNames[c] +
						       " channel has no positive constant light; is the face in the frame?");
			const double scale = l[0] / kSqrt4Pi;
			out.lighting.col(c) = (l / scale).cast<float>();
			for (std::size_t k = 0; k < texels; ++k)
				out.albedo[3 * k + c] = static_cast<float>(out.albedo[3 * k + c] * scale);
		}

		// (b) Albedo given the lighting: preconditioned Richardson on the texel least squares,
		// ρ ← ρ + D⁻¹ Aᵀ(I − Aρ) with A the bilinear splat scaled by shading and
		// D_k = Σ_o w_o,k s_o² (its row sums). D dominates AᵀA, so every sweep lowers the residual;
		// the smooth part of the albedo converges in one sweep, texel-scale detail in a few.
		std::fill(diagonal.begin(), diagonal.end(), Eigen::Vector3f::Zero());
		for (std::size_t o = 0; o < count; ++o) {
			shading[o] = out.lighting.transpose() * basis_[o];
			const Eigen::Vector3f s2 = shading[o].cwiseProduct(shading[o]) + Eigen::Vector3f::Constant(kAlbedoDamping);
			const Taps &t = taps_[o];
			for (int q = 0; q < 4; ++q)
				diagonal[t.texel[q]] += t.weight[q] * s2;
		}
		for (int sweep = 0; sweep <= settings_.albedoSweeps; ++sweep) {
			std::fill(gradient.begin(), gradient.end(), Eigen::Vector3f::Zero());
			for (std::size_t o = 0; o < count; ++o) {
				const Taps &t = taps_[o];
				const Eigen::Vector3f residual = colour_[o] - shading[o].cwiseProduct(sampleAlbedo(t));
				const Eigen::Vector3f g = shading[o].cwiseProduct(residual);
				for (int q = 0; q < 4; ++q)
					gradient[t.texel[q]] += t.weight[q] * g;
			}
			for (std::size_t k = 0; k < texels; ++k)
				if (known[k] > 0.0f)
					texelRef(out.albedo, static_cast<int>(k)) += gradient[k].cwiseQuotient(diagonal[k]);
		}
		fillHoles(out.albedo, known, size);
	}

	for (float &a : out.albedo)
		a = std::max(a, 0.0f);
	out.valid = true;
	return out;
}

void renderShaded(const render::GBuffer &gbuffer, const Appearance &appearance, ImageView bgrOut) noexcept
{
	const bool usable = appearance.valid && appearance.textureSize >= 2 &&
			    appearance.albedo.size() == 3 * static_cast<std::size_t>(appearance.textureSize) * appearance.textureSize;
	const bool shaped = bgrOut.format == PixelFormat::Bgr888 && !bgrOut.empty() && bgrOut.width == gbuffer.width &&
			    bgrOut.height == gbuffer.height &&
			    gbuffer.triangleId.size() == static_cast<std::size_t>(gbuffer.width) * static_cast<std::size_t>(gbuffer.height);
	assert(shaped && "renderShaded: output must be Bgr888 and the G-buffer's size");
	if (!usable || !shaped)
		return;
	for (int y = 0; y < gbuffer.height; ++y) {
		std::uint8_t *row = bgrOut.row(0, y);
		for (int x = 0; x < gbuffer.width; ++x) {
			const std::size_t i = gbuffer.index(x, y);
			if (!gbuffer.covered(i))
				continue;
			const Eigen::Vector3f rgb =
				appearance.albedoAt(gbuffer.uv[i]).cwiseProduct(render::shade(appearance.lighting, gbuffer.normal[i]));
			std::uint8_t *bgr = row + 3 * x;
			bgr[0] = toByte(rgb[2]);
			bgr[1] = toByte(rgb[1]);
			bgr[2] = toByte(rgb[0]);
		}
	}
}

} // namespace moodcam::fit
