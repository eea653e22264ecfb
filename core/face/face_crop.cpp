// Face square resampling (TensorFlow bilinear convention) and input normalisation.
#include "core/face/face_crop.hpp"

#include "core/base/color_convert.hpp"
#include "core/nn/landmark_net.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam {

FaceSquare squareAround(const FaceBox &box) noexcept
{
	const float side = std::max(box.w, box.h);
	return { box.x + 0.5f * box.w - 0.5f * side, box.y + 0.5f * box.h - 0.5f * side, side };
}

FaceSquare squareFromDetection(const FaceBox &d) noexcept { return squareAround(d); }

FaceBox boundsOf(const Landmarks &l) noexcept
{
	float x0 = l[0].x, y0 = l[0].y, x1 = x0, y1 = y0;
	for (const Point2f &p : l) {
		x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
		y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
	}
	return { x0, y0, x1 - x0, y1 - y0 };
}

FaceSquare squareFromLandmarks(const Landmarks &l) noexcept { return squareAround(boundsOf(l)); }

namespace {

inline void fetch(const ImageView &f, int x, int y, float *rgb) noexcept
{
	if (x < 0 || y < 0 || x >= f.width || y >= f.height) {
		rgb[0] = rgb[1] = rgb[2] = 0.0f;
		return;
	}
	std::uint8_t p[3];
	pixelRgb(f, x, y, p);
	rgb[0] = p[0], rgb[1] = p[1], rgb[2] = p[2];
}

} // namespace

void sampleSquare(const ImageView &frame, const FaceSquare &sq, int size, float *out) noexcept
{
	if (!(std::isfinite(sq.x) && std::isfinite(sq.y) && std::isfinite(sq.side) && sq.side > 0.0f) || frame.empty()) {
		std::fill(out, out + size * size * 3, 0.0f);
		return;
	}
	const float step = sq.side / static_cast<float>(size);
	// Far outside the frame everything is black; clamping keeps the integer conversions in range.
	const float maxX = static_cast<float>(frame.width) + 1.0f, maxY = static_cast<float>(frame.height) + 1.0f;
	for (int dy = 0; dy < size; ++dy) {
		const float sy = std::clamp(sq.y + dy * step, -2.0f, maxY);
		const float fy = std::floor(sy);
		const int y0 = static_cast<int>(fy);
		const float wy = sy - fy;
		for (int dx = 0; dx < size; ++dx) {
			const float sx = std::clamp(sq.x + dx * step, -2.0f, maxX);
			const float fx = std::floor(sx);
			const int x0 = static_cast<int>(fx);
			const float wx = sx - fx;
			float a[3], b[3], c[3], d[3];
			fetch(frame, x0, y0, a);
			fetch(frame, x0 + 1, y0, b);
			fetch(frame, x0, y0 + 1, c);
			fetch(frame, x0 + 1, y0 + 1, d);
			float *o = out + (dy * size + dx) * 3;
			for (int ch = 0; ch < 3; ++ch) {
				const float top = a[ch] + (b[ch] - a[ch]) * wx;
				const float bottom = c[ch] + (d[ch] - c[ch]) * wx;
				o[ch] = top + (bottom - top) * wy;
			}
		}
	}
}

void normaliseForLandmarks(const float *rgb, int count, float *out) noexcept
{
	for (int i = 0; i < count; ++i)
		out[i] = (rgb[i] - nn::kLandmarkMeanRgb[i % 3]) / 255.0f;
}

} // namespace moodcam
