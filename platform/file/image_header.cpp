// Image headers read by hand, as far as the size (image_header.hpp).
#include "platform/file/image_header.hpp"

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

namespace moodcam {

namespace {

std::uint32_t be16(const unsigned char *p) { return (std::uint32_t(p[0]) << 8) | p[1]; }
std::uint32_t be32(const unsigned char *p) { return (be16(p) << 16) | be16(p + 2); }
std::uint32_t le16(const unsigned char *p) { return (std::uint32_t(p[1]) << 8) | p[0]; }
std::uint32_t le32(const unsigned char *p) { return (le16(p + 2) << 16) | le16(p); }

bool setSize(std::int64_t w, std::int64_t h, int &width, int &height)
{
	if (w <= 0 || h <= 0 || w > 1 << 30 || h > 1 << 30)
		return false;
	width = static_cast<int>(w);
	height = static_cast<int>(h);
	return true;
}

// JPEG: the markers up to the first start-of-frame, skipping each segment by its length.
bool jpegSize(std::FILE *f, int &width, int &height)
{
	if (std::fseek(f, 2, SEEK_SET) != 0)
		return false;
	for (int segments = 0; segments < 1000; ++segments) {
		int c = std::fgetc(f);
		while (c == 0xFF)
			c = std::fgetc(f);
		if (c == EOF)
			return false;
		const int marker = c;
		if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01)
			continue; // no length
		unsigned char len[2];
		if (std::fread(len, 1, 2, f) != 2 || be16(len) < 2)
			return false;
		const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
		if (sof) {
			unsigned char s[5];
			if (std::fread(s, 1, 5, f) != 5)
				return false;
			return setSize(be16(s + 3), be16(s + 1), width, height);
		}
		if (marker == 0xD9 || std::fseek(f, static_cast<long>(be16(len)) - 2, SEEK_CUR) != 0)
			return false;
	}
	return false;
}

// PNM: "P1".."P6", then width and height as text, with '#' comments between.
bool pnmSize(const unsigned char *b, std::size_t n, int &width, int &height)
{
	std::size_t i = 2;
	long values[2] = { 0, 0 };
	for (long &v : values) {
		while (i < n && (std::isspace(b[i]) || b[i] == '#')) {
			if (b[i] == '#')
				while (i < n && b[i] != '\n')
					++i;
			else
				++i;
		}
		if (i >= n || !std::isdigit(b[i]))
			return false;
		for (int digits = 0; i < n && std::isdigit(b[i]); ++i)
			if (++digits <= 10)
				v = v * 10 + (b[i] - '0');
			else
				return false;
	}
	return setSize(values[0], values[1], width, height);
}

} // namespace

bool imageSizeFromHeader(const char *path, int &width, int &height) noexcept
{
	std::FILE *f = std::fopen(path, "rb");
	if (!f)
		return false;
	unsigned char b[512];
	const std::size_t n = std::fread(b, 1, sizeof(b), f);
	bool ok = false;
	if (n >= 24 && be32(b) == 0x89504E47u && be32(b + 12) == 0x49484452u) // PNG, IHDR first
		ok = setSize(be32(b + 16), be32(b + 20), width, height);
	else if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF)
		ok = jpegSize(f, width, height);
	else if (n >= 26 && b[0] == 'B' && b[1] == 'M') {
		const std::int32_t h = static_cast<std::int32_t>(le32(b + 22));
		ok = setSize(static_cast<std::int32_t>(le32(b + 18)), h < 0 ? -static_cast<std::int64_t>(h) : h, width, height);
	} else if (n >= 30 && be32(b) == 0x52494646u && be32(b + 8) == 0x57454250u) { // RIFF....WEBP
		if (be32(b + 12) == 0x56503858u) // VP8X: 24-bit sizes minus one
			ok = setSize((b[24] | b[25] << 8 | b[26] << 16) + 1, (b[27] | b[28] << 8 | b[29] << 16) + 1, width, height);
		else if (be32(b + 12) == 0x56503820u) // VP8 (lossy): 14-bit sizes after the start code
			ok = setSize(le16(b + 26) & 0x3FFF, le16(b + 28) & 0x3FFF, width, height);
		else if (be32(b + 12) == 0x5650384Cu) // VP8L: 14-bit sizes minus one
			ok = setSize((le32(b + 21) & 0x3FFF) + 1, ((le32(b + 21) >> 14) & 0x3FFF) + 1, width, height);
	} else if (n >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && std::isspace(b[2]))
		ok = pnmSize(b, n, width, height);
	std::fclose(f);
	return ok;
}

} // namespace moodcam
