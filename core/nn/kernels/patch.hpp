// The im2col patch of the 3×3 stride-2 input conv, shared by the fast paths (the reference
// indexes the input directly).
#pragma once

#include <cstdint>

namespace moodcam::nn {

// The 27 inputs (ky, kx, channel) under output pixel (y, x) of a [h][w][3] input, with TF "same"
// padding (zeros past the bottom/right edge); patch[27] is zero so pairs of values can be read.
inline void gatherPatch(const std::int16_t *in, int h, int w, int y, int x, std::int16_t *patch) noexcept
{
	for (int ky = 0; ky < 3; ++ky)
		for (int kx = 0; kx < 3; ++kx) {
			const int iy = 2 * y + ky, ix = 2 * x + kx;
			std::int16_t *d = patch + (ky * 3 + kx) * 3;
			if (iy < h && ix < w) {
				const std::int16_t *s = in + (iy * w + ix) * 3;
				d[0] = s[0], d[1] = s[1], d[2] = s[2];
			} else {
				d[0] = d[1] = d[2] = 0;
			}
		}
	patch[27] = 0;
}

} // namespace moodcam::nn
