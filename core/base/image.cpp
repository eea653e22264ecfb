// Pixel-format geometry and plain copies.
#include "core/base/image.hpp"

#include <cctype>
#include <cstring>
#include <initializer_list>

namespace moodcam {

const char *frameFitName(FrameFit fit) noexcept
{
	switch (fit) {
	case FrameFit::Crop:
		return "crop";
	case FrameFit::Letterbox:
		return "letterbox";
	case FrameFit::Stretch:
		return "stretch";
	}
	return "?";
}

bool parseFrameFit(const char *name, FrameFit &out) noexcept
{
	for (FrameFit f : { FrameFit::Crop, FrameFit::Letterbox, FrameFit::Stretch })
		if (std::strcmp(name, frameFitName(f)) == 0) {
			out = f;
			return true;
		}
	return false;
}

const char *pixelFormatName(PixelFormat format) noexcept
{
	switch (format) {
	case PixelFormat::Rgb888:
		return "rgb888";
	case PixelFormat::Bgr888:
		return "bgr888";
	case PixelFormat::Yuyv:
		return "yuyv";
	case PixelFormat::Nv12:
		return "nv12";
	}
	return "unknown";
}

bool parsePixelFormat(const char *name, PixelFormat &out) noexcept
{
	static constexpr PixelFormat kAll[] = { PixelFormat::Rgb888, PixelFormat::Bgr888, PixelFormat::Yuyv, PixelFormat::Nv12 };
	for (PixelFormat f : kAll) {
		const char *a = pixelFormatName(f);
		const char *b = name;
		while (*a && *b && *a == std::tolower(static_cast<unsigned char>(*b))) {
			++a;
			++b;
		}
		if (*a == '\0' && *b == '\0') {
			out = f;
			return true;
		}
	}
	return false;
}

int planeCount(PixelFormat format) noexcept { return format == PixelFormat::Nv12 ? 2 : 1; }

std::size_t minStrideBytes(PixelFormat format, int width, int plane) noexcept
{
	const auto w = static_cast<std::size_t>(width);
	switch (format) {
	case PixelFormat::Rgb888:
	case PixelFormat::Bgr888:
		return plane == 0 ? 3 * w : 0;
	case PixelFormat::Yuyv:
		return plane == 0 ? 2 * w : 0;
	case PixelFormat::Nv12:
		return plane < 2 ? w : 0; // the UV plane holds w/2 pairs of bytes
	}
	return 0;
}

int planeRows(PixelFormat format, int height, int plane) noexcept
{
	if (format == PixelFormat::Nv12)
		return plane == 0 ? height : (plane == 1 ? height / 2 : 0);
	return plane == 0 ? height : 0;
}

std::size_t imageBytes(PixelFormat format, int width, int height) noexcept
{
	std::size_t total = 0;
	for (int p = 0; p < planeCount(format); ++p)
		total += minStrideBytes(format, width, p) * static_cast<std::size_t>(planeRows(format, height, p));
	return total;
}

bool sizeValidFor(PixelFormat format, int width, int height) noexcept
{
	if (width <= 0 || height <= 0)
		return false;
	switch (format) {
	case PixelFormat::Yuyv:
		return width % 2 == 0;
	case PixelFormat::Nv12:
		return width % 2 == 0 && height % 2 == 0;
	default:
		return true;
	}
}

ImageView packedView(std::uint8_t *data, PixelFormat format, int width, int height) noexcept
{
	ImageView v;
	v.width = width;
	v.height = height;
	v.format = format;
	std::uint8_t *p = data;
	for (int i = 0; i < planeCount(format); ++i) {
		v.planes[i] = p;
		v.strides[i] = minStrideBytes(format, width, i);
		p += v.strides[i] * static_cast<std::size_t>(planeRows(format, height, i));
	}
	return v;
}

void copyImage(const ImageView &src, const ImageView &dst) noexcept
{
	for (int p = 0; p < planeCount(src.format); ++p) {
		const std::size_t rowBytes = minStrideBytes(src.format, src.width, p);
		const int rows = planeRows(src.format, src.height, p);
		if (src.strides[p] == rowBytes && dst.strides[p] == rowBytes) {
			std::memcpy(dst.planes[p], src.planes[p], rowBytes * static_cast<std::size_t>(rows));
			continue;
		}
		for (int y = 0; y < rows; ++y)
			std::memcpy(dst.row(p, y), src.row(p, y), rowBytes);
	}
}

} // namespace moodcam
