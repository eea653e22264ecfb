// Scalar fixed-point pixel-format conversions; see color_convert.hpp for the equations.
#include "core/base/color_convert.hpp"

#include <cstdint>

namespace moodcam {

namespace {

inline std::uint8_t clamp8(int v) noexcept { return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v)); }

inline std::uint8_t lumaOf(int r, int g, int b) noexcept
{
	return static_cast<std::uint8_t>(((66 * r + 129 * g + 25 * b + 128) >> 8) + 16);
}
inline std::uint8_t cbOf(int r, int g, int b) noexcept
{
	return static_cast<std::uint8_t>(((-38 * r - 74 * g + 112 * b + 128) >> 8) + 128);
}
inline std::uint8_t crOf(int r, int g, int b) noexcept { return static_cast<std::uint8_t>(((112 * r - 94 * g - 18 * b + 128) >> 8) + 128); }

// Writes one pixel in R,G,B order at offsets (ri, 1, bi).
inline void yuvToRgb(int y, int cb, int cr, std::uint8_t *px, int ri, int bi) noexcept
{
	const int c = 298 * (y - 16);
	const int d = cb - 128;
	const int e = cr - 128;
	px[ri] = clamp8((c + 409 * e + 128) >> 8);
	px[1] = clamp8((c - 100 * d - 208 * e + 128) >> 8);
	px[bi] = clamp8((c + 516 * d + 128) >> 8);
}

bool isRgbLike(PixelFormat f) noexcept { return f == PixelFormat::Rgb888 || f == PixelFormat::Bgr888; }
int redIndex(PixelFormat f) noexcept { return f == PixelFormat::Rgb888 ? 0 : 2; }

void swapRgb(const ImageView &src, const ImageView &dst) noexcept
{
	for (int y = 0; y < src.height; ++y) {
		const std::uint8_t *s = src.row(0, y);
		std::uint8_t *d = dst.row(0, y);
		for (int x = 0; x < src.width; ++x, s += 3, d += 3) {
			const std::uint8_t a = s[0], b = s[1], c = s[2];
			d[0] = c;
			d[1] = b;
			d[2] = a;
		}
	}
}

void rgbToYuyv(const ImageView &src, const ImageView &dst) noexcept
{
	const int ri = redIndex(src.format), bi = 2 - ri;
	for (int y = 0; y < src.height; ++y) {
		const std::uint8_t *s = src.row(0, y);
		std::uint8_t *d = dst.row(0, y);
		for (int x = 0; x < src.width; x += 2, s += 6, d += 4) {
			const int r0 = s[ri], g0 = s[1], b0 = s[bi];
			const int r1 = s[3 + ri], g1 = s[4], b1 = s[3 + bi];
			const int r = (r0 + r1 + 1) >> 1, g = (g0 + g1 + 1) >> 1, b = (b0 + b1 + 1) >> 1;
			d[0] = lumaOf(r0, g0, b0);
			d[1] = cbOf(r, g, b);
			d[2] = lumaOf(r1, g1, b1);
			d[3] = crOf(r, g, b);
		}
	}
}

void yuyvToRgb(const ImageView &src, const ImageView &dst) noexcept
{
	const int ri = redIndex(dst.format), bi = 2 - ri;
	for (int y = 0; y < src.height; ++y) {
		const std::uint8_t *s = src.row(0, y);
		std::uint8_t *d = dst.row(0, y);
		for (int x = 0; x < src.width; x += 2, s += 4, d += 6) {
			yuvToRgb(s[0], s[1], s[3], d, ri, bi);
			yuvToRgb(s[2], s[1], s[3], d + 3, ri, bi);
		}
	}
}

void rgbToNv12(const ImageView &src, const ImageView &dst) noexcept
{
	const int ri = redIndex(src.format), bi = 2 - ri;
	for (int y = 0; y < src.height; y += 2) {
		const std::uint8_t *s0 = src.row(0, y);
		const std::uint8_t *s1 = src.row(0, y + 1);
		std::uint8_t *y0 = dst.row(0, y);
		std::uint8_t *y1 = dst.row(0, y + 1);
		std::uint8_t *uv = dst.row(1, y / 2);
		for (int x = 0; x < src.width; x += 2, s0 += 6, s1 += 6, y0 += 2, y1 += 2, uv += 2) {
			int rs = 0, gs = 0, bs = 0;
			const std::uint8_t *px[4] = { s0, s0 + 3, s1, s1 + 3 };
			for (const std::uint8_t *p : px) {
				rs += p[ri];
				gs += p[1];
				bs += p[bi];
			}
			y0[0] = lumaOf(s0[ri], s0[1], s0[bi]);
			y0[1] = lumaOf(s0[3 + ri], s0[4], s0[3 + bi]);
			y1[0] = lumaOf(s1[ri], s1[1], s1[bi]);
			y1[1] = lumaOf(s1[3 + ri], s1[4], s1[3 + bi]);
			const int r = (rs + 2) >> 2, g = (gs + 2) >> 2, b = (bs + 2) >> 2;
			uv[0] = cbOf(r, g, b);
			uv[1] = crOf(r, g, b);
		}
	}
}

void nv12ToRgb(const ImageView &src, const ImageView &dst) noexcept
{
	const int ri = redIndex(dst.format), bi = 2 - ri;
	for (int y = 0; y < src.height; ++y) {
		const std::uint8_t *ys = src.row(0, y);
		const std::uint8_t *uv = src.row(1, y / 2);
		std::uint8_t *d = dst.row(0, y);
		for (int x = 0; x < src.width; x += 2, ys += 2, uv += 2, d += 6) {
			yuvToRgb(ys[0], uv[0], uv[1], d, ri, bi);
			yuvToRgb(ys[1], uv[0], uv[1], d + 3, ri, bi);
		}
	}
}

void yuyvToNv12(const ImageView &src, const ImageView &dst) noexcept
{
	for (int y = 0; y < src.height; y += 2) {
		const std::uint8_t *s0 = src.row(0, y);
		const std::uint8_t *s1 = src.row(0, y + 1);
		std::uint8_t *y0 = dst.row(0, y);
		std::uint8_t *y1 = dst.row(0, y + 1);
		std::uint8_t *uv = dst.row(1, y / 2);
		for (int x = 0; x < src.width; x += 2, s0 += 4, s1 += 4, y0 += 2, y1 += 2, uv += 2) {
			y0[0] = s0[0];
			y0[1] = s0[2];
			y1[0] = s1[0];
			y1[1] = s1[2];
			uv[0] = static_cast<std::uint8_t>((s0[1] + s1[1] + 1) >> 1);
			uv[1] = static_cast<std::uint8_t>((s0[3] + s1[3] + 1) >> 1);
		}
	}
}

void nv12ToYuyv(const ImageView &src, const ImageView &dst) noexcept
{
	for (int y = 0; y < src.height; ++y) {
		const std::uint8_t *ys = src.row(0, y);
		const std::uint8_t *uv = src.row(1, y / 2);
		std::uint8_t *d = dst.row(0, y);
		for (int x = 0; x < src.width; x += 2, ys += 2, uv += 2, d += 4) {
			d[0] = ys[0];
			d[1] = uv[0];
			d[2] = ys[1];
			d[3] = uv[1];
		}
	}
}

} // namespace

void pixelRgb(const ImageView &image, int x, int y, std::uint8_t rgb[3]) noexcept
{
	switch (image.format) {
	case PixelFormat::Rgb888:
	case PixelFormat::Bgr888: {
		const std::uint8_t *p = image.row(0, y) + 3 * x;
		const int ri = redIndex(image.format);
		rgb[0] = p[ri], rgb[1] = p[1], rgb[2] = p[2 - ri];
		return;
	}
	case PixelFormat::Yuyv: {
		const std::uint8_t *p = image.row(0, y) + 4 * (x / 2);
		yuvToRgb(p[(x & 1) * 2], p[1], p[3], rgb, 0, 2);
		return;
	}
	case PixelFormat::Nv12: {
		const std::uint8_t *uv = image.row(1, y / 2) + 2 * (x / 2);
		yuvToRgb(image.row(0, y)[x], uv[0], uv[1], rgb, 0, 2);
		return;
	}
	}
}

bool canConvert(const ImageView &src, const ImageView &dst) noexcept
{
	return !src.empty() && !dst.empty() && src.width == dst.width && src.height == dst.height &&
	       sizeValidFor(src.format, src.width, src.height) && sizeValidFor(dst.format, dst.width, dst.height);
}

bool convertImage(const ImageView &src, const ImageView &dst) noexcept
{
	if (!canConvert(src, dst))
		return false;
	const PixelFormat s = src.format, d = dst.format;
	if (s == d)
		copyImage(src, dst);
	else if (isRgbLike(s) && isRgbLike(d))
		swapRgb(src, dst);
	else if (isRgbLike(s) && d == PixelFormat::Yuyv)
		rgbToYuyv(src, dst);
	else if (isRgbLike(s) && d == PixelFormat::Nv12)
		rgbToNv12(src, dst);
	else if (s == PixelFormat::Yuyv && isRgbLike(d))
		yuyvToRgb(src, dst);
	else if (s == PixelFormat::Nv12 && isRgbLike(d))
		nv12ToRgb(src, dst);
	else if (s == PixelFormat::Yuyv && d == PixelFormat::Nv12)
		yuyvToNv12(src, dst);
	else if (s == PixelFormat::Nv12 && d == PixelFormat::Yuyv)
		nv12ToYuyv(src, dst);
	else
		return false;
	return true;
}

} // namespace moodcam
