// Pixel-format conversions in fixed point (ITU-R BT.601, limited "video" range).
//
// RGB -> YCbCr, 8-bit fixed point (coefficients x 256):
//   Y  = ((  66 R + 129 G +  25 B + 128) >> 8) + 16
//   Cb = (( -38 R -  74 G + 112 B + 128) >> 8) + 128
//   Cr = (( 112 R -  94 G -  18 B + 128) >> 8) + 128
// YCbCr -> RGB, with C = Y - 16, D = Cb - 128, E = Cr - 128:
//   R = clamp((298 C + 409 E + 128) >> 8)
//   G = clamp((298 C - 100 D - 208 E + 128) >> 8)
//   B = clamp((298 C + 516 D + 128) >> 8)
// Chroma of a 2x1 (YUYV) or 2x2 (NV12) block is taken from the rounded mean of its RGB pixels;
// on the way back each chroma sample is repeated over its block.
#pragma once

#include "core/base/image.hpp"

namespace moodcam {

// True when convertImage() can convert src into dst: both non-empty, same width and height,
// sizes valid for both formats.
bool canConvert(const ImageView &src, const ImageView &dst) noexcept;

// Converts (or copies, for equal formats) src into dst. Returns false, writing nothing,
// when canConvert() is false. Allocation-free.
bool convertImage(const ImageView &src, const ImageView &dst) noexcept;

// The R, G, B bytes of pixel (x, y), which must lie inside a non-empty image.
void pixelRgb(const ImageView &image, int x, int y, std::uint8_t rgb[3]) noexcept;

} // namespace moodcam
