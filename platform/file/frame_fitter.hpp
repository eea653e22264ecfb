// Brings a frame of one size to another, keeping its proportions unless told to stretch: the one
// place where files, images and cameras that deliver another size than asked meet input.fit.
#pragma once

#include "core/base/image.hpp"

#include <memory>

namespace moodcam {

class FrameFitter
{
public:
	explicit FrameFitter(FrameFit mode);
	~FrameFitter();
	FrameFitter(FrameFitter &&) noexcept;
	FrameFitter &operator=(FrameFitter &&) noexcept;

	FrameFit mode() const noexcept { return mode_; }
	// src (any size and format) into dst (any size and format): crop the middle to dst's
	// proportions and fill it, letterbox all of it onto black, or stretch it. Working buffers are
	// kept between calls, so frames of an unchanging size allocate nothing. False when a format
	// cannot be converted or the scaling fails.
	bool fit(const ImageView &src, const ImageView &dst) noexcept;

private:
	struct Buffers;
	FrameFit mode_;
	std::unique_ptr<Buffers> buffers_;
};

} // namespace moodcam
