// The HDMI sink's GPU path: frames drawn with GLES into GBM buffers of the display's card, which the
// sink flips to. The GPU scales (bilinear) where the dumb path samples nearest pixels on the CPU.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/image.hpp"
#include "core/base/status.hpp"
#include "platform/drm/drm_api.hpp"

#include <memory>
#include <string>

namespace moodcam {

// Owns a GBM device on the card's fd (which stays the caller's and must outlive it), a GBM surface
// of the mode's size in XRGB8888, an EGL window surface on it with a GLES 3 context, and one KMS
// framebuffer per GBM buffer (made the first time the buffer comes round, then kept with it). The
// context is made current in create() and again in present() when another one is.
class GlScanout
{
public:
	// maxWidth × maxHeight: the largest frame present() takes (its texture is allocated here).
	static Result<std::unique_ptr<GlScanout>> create(DrmApi &api, int fd, const std::string &cardPath, int width, int height,
							 int maxWidth, int maxHeight);
	~GlScanout();
	GlScanout(const GlScanout &) = delete;
	GlScanout &operator=(const GlScanout &) = delete;

	// Draws a BGR888 or RGB888 frame into rect on black, swaps, and gives the framebuffer to flip
	// to. The buffer before it stays locked until released(). 0 on failure (see lastError()).
	std::uint32_t present(const ImageView &frame, const DrmSinkRect &rect) noexcept;
	// The flip to the last presented buffer completed: the one shown before goes back to the surface.
	void released() noexcept;
	// The flip to the last presented buffer was refused: it goes back to the surface unshown.
	void notFlipped() noexcept;
	// Draws nothing but black: the first framebuffer, set with the mode.
	std::uint32_t presentBlack() noexcept;
	const char *lastError() const noexcept { return error_.c_str(); }
	const std::string &renderer() const noexcept { return renderer_; } // GL_RENDERER
	// "frames through dmabufs" (two dumb buffers of the card imported as EGL images, the frame
	// written into one in turn), or "frames uploaded (why not)" (glTexSubImage2D).
	const std::string &framePath() const noexcept { return frames_; }

private:
	struct Impl;
	explicit GlScanout(std::unique_ptr<Impl> impl);
	std::uint32_t swapAndLock() noexcept;

	std::unique_ptr<Impl> impl_;
	ErrorText error_;
	std::string renderer_;
	std::string frames_;
};

} // namespace moodcam
