// Face square resampling (TensorFlow bilinear convention) and input normalisation.
#include "core/face/face_crop.hpp"

#include "core/base/color_convert.hpp"
#include "core/nn/landmark_net.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam {

FaceSquare squareAround(const FaceBox &box) noexcept
{
	if (!(std::isfinite(box.x) && std::isfinite(box.y) && std::isfinite(box.w) && std::isfinite(box.h)) ||
	    !(box.w >= 1.0f && box.h >= 1.0f) || std::fabs(box.x) > 1e6f || std::fabs(box.y) > 1e6f || box.w > 1e6f || box.h > 1e6f)
		return {};
	const int x = static_cast<int>(std::floor(box.x)), y = static_cast<int>(std::floor(box.y));
	const int w = static_cast<int>(box.w), h = static_cast<int>(box.h);
	const int d = std::abs(w - h);
	const int before = d - (d + 1) / 2; // JavaScript's Math.round(d / 2) goes after the box
	FaceSquare sq;
	sq.side = static_cast<float>(std::max(w, h));
	sq.x = static_cast<float>(h > w ? x - before : x);
	sq.y = static_cast<float>(w > h ? y - before : y);
	sq.x0 = x, sq.y0 = y, sq.x1 = x + w, sq.y1 = y + h;
	return sq;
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

BoxFraming framingOf(const FaceBox &box, const Landmarks &l) noexcept
{
	const FaceBox b = boundsOf(l);
	if (!(b.w > 0.0f && b.h > 0.0f))
		return kDetectorFraming;
	const BoxFraming m = kDetectorFraming, sd = kDetectorFramingSd;
	auto within = [](float v, float mean, float spread) {
		return std::isfinite(v) ? std::clamp(v, mean - 2.0f * spread, mean + 2.0f * spread) : mean;
	};
	return { within((box.x + 0.5f * box.w - b.x - 0.5f * b.w) / b.w, m.shiftX, sd.shiftX),
		 within((box.y + 0.5f * box.h - b.y - 0.5f * b.h) / b.h, m.shiftY, sd.shiftY), within(box.w / b.w, m.width, sd.width),
		 within(box.h / b.h, m.height, sd.height) };
}

FaceBox boxAround(const Landmarks &l, const BoxFraming &f) noexcept
{
	const FaceBox b = boundsOf(l);
	const float cx = b.x + (0.5f + f.shiftX) * b.w, cy = b.y + (0.5f + f.shiftY) * b.h;
	const float w = f.width * b.w, h = f.height * b.h;
	return { cx - 0.5f * w, cy - 0.5f * h, w, h };
}

FaceSquare squareFromLandmarks(const Landmarks &l) noexcept { return squareAround(boxAround(l)); }

namespace {

inline void fetch(const ImageView &f, const FaceSquare &sq, int x, int y, float *rgb) noexcept
{
	if (x < 0 || y < 0 || x >= f.width || y >= f.height || x < sq.x0 || y < sq.y0 || x >= sq.x1 || y >= sq.y1) {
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
			fetch(frame, sq, x0, y0, a);
			fetch(frame, sq, x0 + 1, y0, b);
			fetch(frame, sq, x0, y0 + 1, c);
			fetch(frame, sq, x0 + 1, y0 + 1, d);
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
