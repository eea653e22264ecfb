// The face, mouth and eye layers on the CPU: the rasterizer's G-buffer of the target mesh, the
// source frame sampled through the source mesh, the hole fans warped in 2D.
#include "core/composite/cpu_layers.hpp"

#include "core/render/spherical_harmonics.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam::composite {

namespace {

// Bilinear sample of a Bgr888 image at (x, y), pixel centres at integers, edges clamped; 0..255.
Eigen::Vector3f sampleBgr(const ImageView &image, float x, float y) noexcept
{
	x = std::clamp(x, 0.0f, static_cast<float>(image.width - 1));
	y = std::clamp(y, 0.0f, static_cast<float>(image.height - 1));
	const int x0 = std::min(static_cast<int>(x), image.width - 1), y0 = std::min(static_cast<int>(y), image.height - 1);
	const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
	const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
	const std::uint8_t *r0 = image.row(0, y0), *r1 = image.row(0, y1);
	Eigen::Vector3f out;
	for (int c = 0; c < 3; ++c) {
		const float top = r0[3 * x0 + c] + fx * (r0[3 * x1 + c] - r0[3 * x0 + c]);
		const float bottom = r1[3 * x0 + c] + fx * (r1[3 * x1 + c] - r1[3 * x0 + c]);
		out[c] = top + fy * (bottom - top);
	}
	return out;
}

Eigen::Vector2f project(const render::Camera &camera, const Eigen::Vector3f &p) noexcept
{
	const float z = std::max(p.z(), 1e-6f);
	return { camera.focalPx * p.x() / z + camera.cx, camera.focalPx * p.y() / z + camera.cy };
}

// Step 2b at frame pixel (x, y) of weight w: out holds C − S(p) in 0..1, src the pixel S(p).
void mixMouthInterior(const MouthInterior &mouth, float w, int x, int y, const std::uint8_t *src, float *out) noexcept
{
	const Eigen::Vector4f drawn = mouthInteriorAt(mouth, Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y)));
	const float a = mouth.amount * std::min(w, 1.0f) * drawn[3];
	for (int c = 0; c < 3; ++c)
		out[c] += a * (drawn[c] - (out[c] + static_cast<float>(src[c]) / 255.0f));
}

// Twice the signed area of (a, b, p).
float edge(const Eigen::Vector2f &a, const Eigen::Vector2f &b, const Eigen::Vector2f &p) noexcept
{
	return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

} // namespace

Status CpuLayers::configure(const CompositorSettings &settings)
{
	if (settings.width <= 0 || settings.height <= 0)
		return invalidArgument("CPU compositor: frame size " + std::to_string(settings.width) + "x" +
				       std::to_string(settings.height) + " must be positive");
	settings_ = settings;
	MOODCAM_TRY(rasterizer_.configure(settings.width, settings.height));
	gbuffer_.resize(settings.width, settings.height); // the capacity every smaller region reuses
	layers_.assign(static_cast<std::size_t>(settings.width) * static_cast<std::size_t>(settings.height) * 4, 0.0f);
	return Status::ok();
}

void CpuLayers::draw(const FaceLayers &layers, const ImageView &frame) noexcept
{
	const PixelRect &r = layers.region;
	const int w = r.width, h = r.height;
	std::fill(layers_.begin(), layers_.begin() + static_cast<std::ptrdiff_t>(w) * h * 4, 0.0f);
	// The region's own camera: the frame's, shifted.
	render::Camera camera = layers.camera;
	camera.cx -= static_cast<float>(r.x);
	camera.cy -= static_cast<float>(r.y);
	camera.width = w;
	camera.height = h;
	if (!rasterizer_.configure(w, h))
		return;
	gbuffer_.resize(w, h); // within the capacity from configure(): no heap
	const render::MeshView mesh { layers.targetPositions, layers.targetNormals, layers.triangles, layers.triangleUvs, layers.uvs };
	rasterizer_.rasterize(mesh, camera, gbuffer_);

	const fit::Appearance &appearance = *layers.appearance;
	const bool lining = layers.mouth.amount > 0.0f && layers.mouthLining.size() == layers.targetPositions.size();
	for (int y = 0; y < h; ++y) {
		const std::uint8_t *src = frame.row(0, r.y + y) + 3 * r.x;
		for (int x = 0; x < w; ++x) {
			const std::size_t i = gbuffer_.index(x, y);
			const int t = gbuffer_.triangleId[i];
			if (t < 0)
				continue;
			const render::Triangle &tri = layers.triangles[static_cast<std::size_t>(t)];
			const Eigen::Vector3f &l = gbuffer_.barycentric[i];
			const Eigen::Vector3f q3 = l[0] * layers.sourcePositions[tri[0]] + l[1] * layers.sourcePositions[tri[1]] +
						   l[2] * layers.sourcePositions[tri[2]];
			Eigen::Vector3f n = l[0] * layers.sourceNormals[tri[0]] + l[1] * layers.sourceNormals[tri[1]] +
					    l[2] * layers.sourceNormals[tri[2]];
			const float norm = n.norm();
			n = norm > 1e-12f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f(0.0f, 0.0f, -1.0f);
			const Eigen::Vector2f q = project(layers.camera, q3);
			const Eigen::Vector3f moved = sampleBgr(frame, q.x(), q.y());
			const Eigen::Vector3f rgb = appearance.albedoAt(gbuffer_.uv[i])
							    .cwiseProduct(render::shade(appearance.lighting, gbuffer_.normal[i]) -
									  render::shade(appearance.lighting, n));
			float *out = &layers_[i * 4];
			out[0] = (moved[0] - src[3 * x + 0]) / 255.0f + rgb[2];
			out[1] = (moved[1] - src[3 * x + 1]) / 255.0f + rgb[1];
			out[2] = (moved[2] - src[3 * x + 2]) / 255.0f + rgb[0];
			out[3] = 1.0f;
			if (lining) {
				const float w = l[0] * layers.mouthLining[tri[0]] + l[1] * layers.mouthLining[tri[1]] +
						l[2] * layers.mouthLining[tri[2]];
				if (w > 0.0f)
					mixMouthInterior(layers.mouth, w, r.x + x, r.y + y, src + 3 * x, out);
			}
		}
	}

	// The hole fans, behind the face: only pixels the face leaves uncovered.
	for (int h = 0; h < kMaxHoles; ++h)
		drawFan(layers, h, camera, frame);
}

void CpuLayers::drawFan(const FaceLayers &layers, int hole, const render::Camera &camera, const ImageView &frame) noexcept
{
	const PixelRect &r = layers.region;
	const int w = r.width, h = r.height;
	const std::span<const int> loop = layers.holes[static_cast<std::size_t>(hole)];
	if (loop.size() < 3)
		return;
	const bool interior = hole == 0 && layers.mouth.amount > 0.0f;
	Eigen::Vector3f targetCentre = Eigen::Vector3f::Zero(), sourceCentre = Eigen::Vector3f::Zero();
	for (int v : loop) {
		targetCentre += layers.targetPositions[v];
		sourceCentre += layers.sourcePositions[v];
	}
	targetCentre /= static_cast<float>(loop.size());
	sourceCentre /= static_cast<float>(loop.size());
	const Eigen::Vector2f tc = project(camera, targetCentre), sc = project(layers.camera, sourceCentre);
	for (std::size_t k = 0; k < loop.size(); ++k) {
		const int va = loop[k], vb = loop[(k + 1) % loop.size()];
		const Eigen::Vector2f ta = project(camera, layers.targetPositions[va]), tb = project(camera, layers.targetPositions[vb]);
		const Eigen::Vector2f sa = project(layers.camera, layers.sourcePositions[va]),
				      sb = project(layers.camera, layers.sourcePositions[vb]);
		const float area = edge(tc, ta, tb);
		if (std::abs(area) < 1e-6f)
			continue;
		const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({ tc.x(), ta.x(), tb.x() }))));
		const int x1 = std::min(w - 1, static_cast<int>(std::floor(std::max({ tc.x(), ta.x(), tb.x() }))));
		const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({ tc.y(), ta.y(), tb.y() }))));
		const int y1 = std::min(h - 1, static_cast<int>(std::floor(std::max({ tc.y(), ta.y(), tb.y() }))));
		for (int y = y0; y <= y1; ++y) {
			const std::uint8_t *src = frame.row(0, r.y + y) + 3 * r.x;
			for (int x = x0; x <= x1; ++x) {
				const std::size_t i = gbuffer_.index(x, y);
				float *out = &layers_[i * 4];
				if (out[3] != 0.0f)
					continue; // the face, or an earlier fan triangle
				const Eigen::Vector2f p(static_cast<float>(x), static_cast<float>(y));
				const float b0 = edge(ta, tb, p) / area, b1 = edge(tb, tc, p) / area, b2 = edge(tc, ta, p) / area;
				if (b0 < 0.0f || b1 < 0.0f || b2 < 0.0f)
					continue;
				const Eigen::Vector2f q = b0 * sc + b1 * sa + b2 * sb;
				const Eigen::Vector3f moved = sampleBgr(frame, q.x(), q.y());
				for (int c = 0; c < 3; ++c)
					out[c] = (moved[c] - src[3 * x + c]) / 255.0f;
				out[3] = 1.0f;
				if (interior)
					mixMouthInterior(layers.mouth, 1.0f, r.x + x, r.y + y, src + 3 * x, out);
			}
		}
	}
}

} // namespace moodcam::composite
