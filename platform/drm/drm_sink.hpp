// The HDMI sink: frames scaled and letterboxed onto a KMS display, double-buffered with page flips.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/image.hpp"
#include "platform/api/video_sink.hpp"
#include "platform/drm/drm_api.hpp"

#include <memory>

#include <cstdint>
#include <string>
#include <vector>

namespace moodcam {

class GlScanout;

// How frames reach the display's buffers: scaled on the CPU into dumb buffers, or drawn by GLES into
// GBM buffers of the card (builds with MOODCAM_WITH_GLES).
enum class DrmScanout { Dumb, Gl };

class DrmSink final : public VideoSink
{
public:
	// cardPath: "/dev/dri/card1", or empty for the first of /dev/dri/card0..card3 with a connected
	// display. api must outlive the sink.
	explicit DrmSink(std::string cardPath = {}, DrmApi &api = systemDrmApi(), DrmScanout scanout = DrmScanout::Dumb);
	~DrmSink() override;
	DrmSink(const DrmSink &) = delete;
	DrmSink &operator=(const DrmSink &) = delete;

	// Takes a connected display (HDMI first) at its preferred mode, saves what its CRTC showed, and
	// shows a black framebuffer. format bounds the YUYV / NV12 frames write() takes (their
	// conversion buffer is allocated here) and sets how long write() waits for a flip (one frame
	// period). Opening again closes first.
	Status open(const SinkFormat &format) override;
	// Scales the frame (any size; YUYV / NV12 at most the opened size) to fit the display keeping
	// its aspect ratio, with black bars, and flips to it. When the last flip is still pending after
	// one frame period the frame is dropped and counted. Allocation-free.
	bool write(const ImageView &frame) noexcept override;
	const char *lastError() const noexcept override { return error_.c_str(); }
	// Puts the saved CRTC state back and frees the buffers. Safe to call twice.
	Status close() override;
	// "hdmi on /dev/dri/card1 HDMI-A-1 1920x1080 @60 Hz".
	std::string description() const override;
	// "hdmi on /dev/dri/card1 HDMI-A-1: frames shown 900, dropped 0, page flips completed 900".
	std::string summary() const override;

	bool isOpen() const noexcept { return static_cast<bool>(fd_); }
	// The card in use once open (found or given), else the one given.
	const std::string &cardPath() const noexcept { return cardPath_; }
	const std::string &connectorName() const noexcept { return connectorName_; }
	const DrmMode &mode() const noexcept { return mode_; }
	// Where the last frame was put.
	DrmSinkRect frameRect() const noexcept { return rect_; }
	int flipWaitMs() const noexcept { return flipWaitMs_; }
	// Frames handed to the display (flips queued).
	std::int64_t framesShown() const noexcept { return framesShown_; }
	// Frames not shown because the display had not taken the one before (see lastError()).
	std::int64_t framesDropped() const noexcept { return framesDropped_; }
	// Page flips the kernel reported done (every shown frame's, once the display took it).
	std::int64_t flipsCompleted() const noexcept { return flipsCompleted_; }

private:
	struct Display;
	enum class FlipWait { Done, TimedOut, Failed };

	Status findDisplay(Display &out);
	Status probeCard(DrmFd fd, const std::string &path, Display &out);
	FlipWait waitForFlip(int timeoutMs) noexcept;
	void layoutFor(int frameWidth, int frameHeight) noexcept;
	// The frame as BGR / RGB (YUYV and NV12 converted into bgr_), null on failure; lays it out.
	const ImageView *packed(const ImageView &frame, ImageView &converted) noexcept;
	void draw(const ImageView &frame, int buffer) noexcept;

	std::string requestedPath_;
	DrmApi &api_;
	DrmScanout scanout_;
	std::unique_ptr<GlScanout> gl_; // with DrmScanout::Gl, once open
	std::string cardPath_;
	DrmFd fd_;
	bool master_ = false;
	std::uint32_t connectorId_ = 0;
	std::string connectorName_;
	DrmMode mode_;
	std::uint32_t crtcId_ = 0;
	DrmCrtcInfo savedCrtc_;
	bool crtcTaken_ = false; // savedCrtc_ is to be put back
	DrmDumbFramebuffer buffers_[2];
	DrmSinkRect drawn_[2]; // what each buffer holds outside black: redrawn whole when the rect moves
	int front_ = 0; // the buffer on screen, or on its way there when flipPending_
	bool flipPending_ = false;
	int flipWaitMs_ = 0;

	// Nearest-neighbour maps for the current frame size: source byte offset of each display column,
	// source row of each display row, both sized by the mode at open().
	std::vector<std::uint32_t> sourceXBytes_;
	std::vector<int> sourceY_;
	int layoutWidth_ = 0;
	int layoutHeight_ = 0;
	DrmSinkRect rect_;

	std::vector<std::uint8_t> bgr_; // YUYV / NV12 frames go through BGR first
	int maxWidth_ = 0;
	int maxHeight_ = 0;

	ErrorText error_;
	std::int64_t framesShown_ = 0;
	std::int64_t framesDropped_ = 0;
	std::int64_t flipsCompleted_ = 0;
};

} // namespace moodcam
