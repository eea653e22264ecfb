// An image that owns its pixels: allocated once at construction (configure time), never per frame.
#pragma once

#include "core/base/image.hpp"

#include <cstdint>
#include <utility>
#include <vector>

namespace moodcam {

class OwnedImage
{
public:
	OwnedImage() = default;
	// Zero-filled, tightly packed. The shape must be valid for the format (sizeValidFor()).
	OwnedImage(PixelFormat format, int width, int height)
		: bytes_(imageBytes(format, width, height), 0), view_(packedView(bytes_.data(), format, width, height))
	{}
	OwnedImage(const OwnedImage &) = delete;
	OwnedImage &operator=(const OwnedImage &) = delete;
	// Moving keeps the pixels where they are, so views taken before stay valid; the moved-from
	// image is left empty.
	OwnedImage(OwnedImage &&other) noexcept : bytes_(std::move(other.bytes_)), view_(std::exchange(other.view_, {})) {}
	OwnedImage &operator=(OwnedImage &&other) noexcept
	{
		if (this != &other) {
			bytes_ = std::move(other.bytes_);
			other.bytes_.clear();
			view_ = std::exchange(other.view_, {});
		}
		return *this;
	}

	const ImageView &view() const noexcept { return view_; }
	std::uint8_t *data() noexcept { return bytes_.data(); }
	const std::vector<std::uint8_t> &bytes() const noexcept { return bytes_; }

private:
	std::vector<std::uint8_t> bytes_;
	ImageView view_;
};

} // namespace moodcam
