// An image's size from its header, before anything is decoded: a small file can declare a
// picture of gigabytes (a 877 KB PNG of 30000×30000), and decoding allocates all of it first.
#pragma once

namespace moodcam {

// The largest image an input may hold, each side (the pipeline's own limit).
inline constexpr int kMaxImageSide = 4096;

// PNG, JPEG, BMP, WebP and PNM (P1–P6), recognised by their bytes, not the name. False when the
// format is another or the header cannot be read (the decoder then decides). Allocation-free.
bool imageSizeFromHeader(const char *path, int &width, int &height) noexcept;

} // namespace moodcam
