// Pixel formats and non-owning image views: the currency every stage and back end trades in.
#pragma once

#include <cstddef>
#include <cstdint>

namespace moodcam {

// How a frame of another shape is brought to the pipeline's: cropped to fill it (the default: a
// face keeps its proportions and the frame is full), letterboxed (all of it, black bars), or
// stretched (all of it, distorted).
enum class FrameFit : std::uint8_t { Crop, Letterbox, Stretch };
const char *frameFitName(FrameFit fit) noexcept;
bool parseFrameFit(const char *name, FrameFit &out) noexcept;

enum class PixelFormat : std::uint8_t {
	Rgb888, // packed R, G, B bytes
	Bgr888, // packed B, G, R bytes (OpenCV's order)
	Yuyv, // packed 4:2:2, Y0 U Y1 V per two pixels
	Nv12, // planar 4:2:0: Y plane, then interleaved U V plane at half height
};

const char *pixelFormatName(PixelFormat format) noexcept;
// Parses "rgb888", "bgr888", "yuyv", "nv12" (any case). Returns false for anything else.
bool parsePixelFormat(const char *name, PixelFormat &out) noexcept;

inline constexpr int kMaxPlanes = 2;

int planeCount(PixelFormat format) noexcept;
// Bytes per row of the tightest layout for plane p.
std::size_t minStrideBytes(PixelFormat format, int width, int plane) noexcept;
// Rows of plane p.
int planeRows(PixelFormat format, int height, int plane) noexcept;
// Bytes of a tightly packed image (all planes, contiguous).
std::size_t imageBytes(PixelFormat format, int width, int height) noexcept;
// 4:2:2 and 4:2:0 formats need even sizes.
bool sizeValidFor(PixelFormat format, int width, int height) noexcept;

// A view of pixels owned elsewhere. Copying a view copies pointers, not pixels.
struct ImageView {
	std::uint8_t *planes[kMaxPlanes] = { nullptr, nullptr };
	std::size_t strides[kMaxPlanes] = { 0, 0 };
	int width = 0;
	int height = 0;
	PixelFormat format = PixelFormat::Bgr888;

	bool empty() const noexcept { return planes[0] == nullptr || width <= 0 || height <= 0; }
	std::uint8_t *row(int plane, int y) const noexcept { return planes[plane] + static_cast<std::size_t>(y) * strides[plane]; }
	bool sameShape(const ImageView &o) const noexcept { return width == o.width && height == o.height && format == o.format; }
};

// Lays a tightly packed image of the given shape over contiguous memory (at least imageBytes()).
ImageView packedView(std::uint8_t *data, PixelFormat format, int width, int height) noexcept;

// Copies pixels between views of the same shape (strides may differ).
void copyImage(const ImageView &src, const ImageView &dst) noexcept;

} // namespace moodcam
