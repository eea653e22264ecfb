// Picks a display, its mode and a CRTC, and shows frames on it through two dumb buffers and page flips.
#include "platform/drm/drm_sink.hpp"

#include "core/base/color_convert.hpp"
#if MOODCAM_HAVE_GL_SCANOUT
#include "platform/drm/gl_scanout.hpp"
#else
namespace moodcam {
class GlScanout
{}; // never made in a build without GLES; complete for the sink's unique_ptr
} // namespace moodcam
#endif

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace moodcam {

namespace {

constexpr int kSearchedCards = 4;
constexpr const char *kSearchedCardsText = "/dev/dri/card0..card3";
// A flip completes at the next vertical blank: 42 ms at 24 Hz, the slowest mode in use.
constexpr int kMaxFlipWaitMs = 100;
constexpr int kMaxFrameSide = 16384;

std::string sizeText(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

bool isHdmi(std::uint32_t type) noexcept { return type == kDrmConnectorHdmiA || type == kDrmConnectorHdmiB; }

std::string openHint(int error)
{
	switch (error) {
	case ENOENT:
	case ENODEV:
	case ENXIO:
		return "is a KMS display driver loaded, e.g. dtoverlay=vc4-kms-v3d on a Raspberry Pi?";
	case EACCES:
	case EPERM:
		return "is this user in group 'video'/'render'?";
	case EBUSY:
		return "is another program using it?";
	default:
		return {};
	}
}

// Only the DRM master may set modes; the first program to open a card is master until it closes it.
std::string setCrtcHint(int error)
{
	if (error == EACCES || error == EPERM)
		return "another program, a desktop or a kiosk, is showing on this display: stop it first";
	return {};
}

// Preferred first; a display without one gets its largest mode, the fastest of equals.
const DrmMode &chooseMode(const std::vector<DrmMode> &modes)
{
	for (const DrmMode &m : modes)
		if (m.preferred)
			return m;
	const DrmMode *best = &modes.front();
	for (const DrmMode &m : modes) {
		const long area = static_cast<long>(m.width) * m.height;
		const long bestArea = static_cast<long>(best->width) * best->height;
		if (area > bestArea || (area == bestArea && m.refreshHz > best->refreshHz))
			best = &m;
	}
	return *best;
}

// Fits a frame into the display keeping its aspect ratio, centred, sizes rounded to the nearest pixel.
DrmSinkRect fitRect(int frameWidth, int frameHeight, int displayWidth, int displayHeight) noexcept
{
	const std::int64_t fw = frameWidth, fh = frameHeight, dw = displayWidth, dh = displayHeight;
	std::int64_t w = dw, h = dh;
	if (fw * dh >= fh * dw)
		h = std::clamp<std::int64_t>((2 * fh * dw + fw) / (2 * fw), 1, dh);
	else
		w = std::clamp<std::int64_t>((2 * fw * dh + fh) / (2 * fh), 1, dw);
	DrmSinkRect r;
	r.width = static_cast<int>(w);
	r.height = static_cast<int>(h);
	r.x = static_cast<int>((dw - w) / 2);
	r.y = static_cast<int>((dh - h) / 2);
	return r;
}

// Nearest neighbour, because this runs on the CPU for every pixel of a 1080p display at frame rate;
// the camera frame is usually the display's size or a whole fraction of it, where it is exact.
// XRGB8888 is a little-endian word whatever the CPU: bytes B, G, R, X.
template <int kRed, int kBlue>
void scaleToXrgb(const ImageView &src, const DrmSinkRect &rect, const std::uint32_t *sourceXBytes, const int *sourceY, std::uint8_t *pixels,
		 std::size_t pitchBytes) noexcept
{
	for (int j = 0; j < rect.height; ++j) {
		const std::uint8_t *in = src.row(0, sourceY[j]);
		std::uint8_t *out = pixels + static_cast<std::size_t>(rect.y + j) * pitchBytes + static_cast<std::size_t>(rect.x) * 4;
		for (int i = 0; i < rect.width; ++i, out += 4) {
			const std::uint8_t *p = in + sourceXBytes[i];
			out[0] = p[kBlue];
			out[1] = p[1];
			out[2] = p[kRed];
			out[3] = 0;
		}
	}
}

} // namespace

struct DrmSink::Display {
	DrmFd fd;
	std::string path;
	std::uint32_t connectorId = 0;
	std::string connectorName;
	DrmMode mode;
	std::uint32_t crtcId = 0;
};

DrmSink::DrmSink(std::string cardPath, DrmApi &api, DrmScanout scanout)
	: requestedPath_(std::move(cardPath)), api_(api), scanout_(scanout), cardPath_(requestedPath_)
{}

DrmSink::~DrmSink() { (void)close(); }

Status DrmSink::open(const SinkFormat &format)
{
	(void)close();
	const std::string what = requestedPath_.empty() ? std::string("hdmi") : "hdmi on " + requestedPath_;
	if (format.width <= 0 || format.height <= 0 || format.width > kMaxFrameSide || format.height > kMaxFrameSide)
		return invalidArgument(what + ": frame size " + sizeText(format.width, format.height) + " is not in 1x1.." +
				       sizeText(kMaxFrameSide, kMaxFrameSide));
	if (!(format.fps > 0.0 && format.fps <= 1000.0)) {
		char fps[32];
		std::snprintf(fps, sizeof(fps), "%g", format.fps);
		return invalidArgument(what + ": frame rate " + fps + " fps is not in (0, 1000]");
	}

	Display display;
	MOODCAM_TRY(findDisplay(display));
	// From here the members own what open() makes, so close() undoes a half-done open.
	cardPath_ = display.path;
	fd_ = std::move(display.fd);
	connectorId_ = display.connectorId;
	connectorName_ = display.connectorName;
	mode_ = display.mode;
	crtcId_ = display.crtcId;
	// Fails when someone else is master, or when we already are (the first opener); SetCrtc below
	// then tells which, with the better message.
	master_ = api_.setMaster(fd_.get()) == 0;

	const auto fail = [this](Status status) {
		(void)close();
		return status;
	};
	DrmCrtcInfo saved;
	if (api_.getCrtc(fd_.get(), crtcId_, saved) < 0) {
		const int error = errno;
		return fail(drmStatus("drmModeGetCrtc", cardPath_, error));
	}
	saved.id = crtcId_;
	savedCrtc_ = saved;

	std::uint32_t firstFb = 0;
	if (scanout_ == DrmScanout::Gl) {
#if MOODCAM_HAVE_GL_SCANOUT
		auto gl = GlScanout::create(api_, fd_.get(), cardPath_, mode_.width, mode_.height, format.width, format.height);
		if (!gl.isOk())
			return fail(gl.status());
		gl_ = std::move(gl).value();
		firstFb = gl_->presentBlack();
		if (firstFb == 0)
			return fail(unavailable(gl_->lastError()));
#else
		return fail(unavailable("hdmi-gl: this build draws the display on the CPU only (no MOODCAM_WITH_GLES)"));
#endif
	} else {
		for (int b = 0; b < 2; ++b) {
			Status st = buffers_[b].create(api_, fd_.get(), mode_.width, mode_.height, cardPath_);
			if (!st.isOk())
				return fail(std::move(st));
			std::memset(buffers_[b].pixels(), 0, buffers_[b].sizeBytes());
			drawn_[b] = {};
		}
		firstFb = buffers_[0].fbId();
	}
	if (!gl_) { // the GPU scales on its own
		sourceXBytes_.assign(static_cast<std::size_t>(mode_.width), 0);
		sourceY_.assign(static_cast<std::size_t>(mode_.height), 0);
	}
	layoutWidth_ = 0;
	layoutHeight_ = 0;
	rect_ = {};
	bgr_.assign(imageBytes(PixelFormat::Bgr888, format.width, format.height), 0);
	maxWidth_ = format.width;
	maxHeight_ = format.height;
	flipWaitMs_ = std::clamp(static_cast<int>(std::ceil(1000.0 / format.fps)), 1, kMaxFlipWaitMs);

	if (api_.setCrtc(fd_.get(), crtcId_, firstFb, 0, 0, &connectorId_, 1, &mode_) < 0) {
		const int error = errno;
		return fail(drmStatus("drmModeSetCrtc", cardPath_, error, setCrtcHint(error)));
	}
	crtcTaken_ = true;
	front_ = 0;
	flipPending_ = false;
	framesShown_ = 0;
	framesDropped_ = 0;
	flipsCompleted_ = 0;
	error_.clear();
	return Status::ok();
}

Status DrmSink::findDisplay(Display &out)
{
	if (!requestedPath_.empty()) {
		const int fd = api_.open(requestedPath_.c_str());
		if (fd < 0) {
			const int error = errno;
			return drmStatus("open", requestedPath_, error, openHint(error));
		}
		return probeCard(DrmFd(api_, fd), requestedPath_, out);
	}
	// A Raspberry Pi has the render-only v3d as one card and the display controller as another,
	// in an order that changes between kernels: each card is asked, the first with a display wins.
	std::string notes;
	for (int n = 0; n < kSearchedCards; ++n) {
		const std::string path = "/dev/dri/card" + std::to_string(n);
		const int fd = api_.open(path.c_str());
		if (fd < 0) {
			const int error = errno;
			if (error != ENOENT)
				notes += "; " + drmStatus("open", path, error, openHint(error)).message();
			continue;
		}
		Status st = probeCard(DrmFd(api_, fd), path, out);
		if (st.isOk())
			return st;
		notes += "; " + st.message();
	}
	std::string message = std::string("no DRM card with a connected display (looked at ") + kSearchedCardsText + ")";
	if (!notes.empty())
		message += ": " + notes.substr(2);
	return notFound(std::move(message));
}

Status DrmSink::probeCard(DrmFd fd, const std::string &path, Display &out)
{
	const std::string card = "DRM card " + path;
	DrmResources res;
	if (api_.getResources(fd.get(), res) < 0) {
		const int error = errno;
		const bool noKms = error == EOPNOTSUPP || error == EINVAL;
		return drmStatus("drmModeGetResources", path, error, noKms ? "not a display controller: a render-only GPU?" : "");
	}
	std::vector<DrmConnectorInfo> connectors(res.connectors.size());
	for (std::size_t i = 0; i < res.connectors.size(); ++i) {
		if (api_.getConnector(fd.get(), res.connectors[i], connectors[i]) < 0) {
			const int error = errno;
			return drmStatus("drmModeGetConnector", path, error);
		}
	}
	if (connectors.empty())
		return notFound(card + ": no connectors");

	const DrmConnectorInfo *chosen = nullptr;
	for (int pass = 0; pass < 2 && chosen == nullptr; ++pass)
		for (const DrmConnectorInfo &c : connectors)
			if (c.connected && !c.modes.empty() && (pass == 1 || isHdmi(c.type))) {
				chosen = &c;
				break;
			}
	if (chosen == nullptr) {
		for (const DrmConnectorInfo &c : connectors)
			if (c.connected)
				return notFound(card + ": " + drmConnectorName(c.type, c.typeId) +
						" is connected but offers no modes (is the display switched on?)");
		std::string list;
		for (const DrmConnectorInfo &c : connectors)
			list += (list.empty() ? "" : ", ") + drmConnectorName(c.type, c.typeId) + " disconnected";
		return notFound(card + ": no connected display (" + list + "; is the cable plugged in?)");
	}
	const std::string name = drmConnectorName(chosen->type, chosen->typeId);

	// The CRTC already driving the connector (the console's) needs no rerouting; otherwise the
	// first CRTC one of its encoders can take.
	std::uint32_t crtcId = 0;
	if (chosen->encoderId != 0) {
		DrmEncoderInfo encoder;
		if (api_.getEncoder(fd.get(), chosen->encoderId, encoder) == 0 && encoder.crtcId != 0 &&
		    std::find(res.crtcs.begin(), res.crtcs.end(), encoder.crtcId) != res.crtcs.end())
			crtcId = encoder.crtcId;
	}
	for (std::size_t e = 0; e < chosen->encoders.size() && crtcId == 0; ++e) {
		DrmEncoderInfo encoder;
		if (api_.getEncoder(fd.get(), chosen->encoders[e], encoder) < 0) {
			const int error = errno;
			return drmStatus("drmModeGetEncoder", path, error);
		}
		for (std::size_t i = 0; i < res.crtcs.size() && i < 32; ++i)
			if (encoder.possibleCrtcs & (1u << i)) {
				crtcId = res.crtcs[i];
				break;
			}
	}
	if (crtcId == 0)
		return unavailable(card + ": no CRTC can drive " + name + " (" + std::to_string(chosen->encoders.size()) + " encoders, " +
				   std::to_string(res.crtcs.size()) + " CRTCs)");

	const DrmMode &mode = chooseMode(chosen->modes);
	if (mode.width <= 0 || mode.height <= 0 || mode.width > kMaxFrameSide || mode.height > kMaxFrameSide)
		return invalidArgument(card + ": " + name + " offers the unusable mode " + sizeText(mode.width, mode.height));

	out.fd = std::move(fd);
	out.path = path;
	out.connectorId = chosen->id;
	out.connectorName = name;
	out.mode = mode;
	out.crtcId = crtcId;
	return Status::ok();
}

DrmSink::FlipWait DrmSink::waitForFlip(int timeoutMs) noexcept
{
	char text[128];
	const int ready = api_.poll(fd_.get(), timeoutMs);
	if (ready < 0) {
		const int error = errno;
		error_.set("poll on %s: %s", cardPath_.c_str(), drmErrnoText(error, text, sizeof(text)));
		return FlipWait::Failed;
	}
	if (ready == 0)
		return FlipWait::TimedOut;
	int flips = 0;
	if (api_.handleEvents(fd_.get(), flips) < 0) {
		const int error = errno;
		error_.set("drmHandleEvent on %s: %s", cardPath_.c_str(), drmErrnoText(error, text, sizeof(text)));
		return FlipWait::Failed;
	}
	// Only our flips send events, and only one is ever in flight.
	if (flips > 0) {
		flipPending_ = false;
		flipsCompleted_ += flips;
#if MOODCAM_HAVE_GL_SCANOUT
		if (gl_)
			gl_->released();
#endif
	}
	return flipPending_ ? FlipWait::TimedOut : FlipWait::Done;
}

void DrmSink::layoutFor(int frameWidth, int frameHeight) noexcept
{
	rect_ = fitRect(frameWidth, frameHeight, mode_.width, mode_.height);
	layoutWidth_ = frameWidth;
	layoutHeight_ = frameHeight;
	if (gl_) // the GPU scales: the rect is all it needs
		return;
	// Each display pixel samples the source pixel under its centre: floor((i + 0.5) * source / shown).
	for (int i = 0; i < rect_.width; ++i)
		sourceXBytes_[static_cast<std::size_t>(i)] =
			static_cast<std::uint32_t>((std::int64_t { 2 * i + 1 } * frameWidth) / (std::int64_t { 2 } * rect_.width) * 3);
	for (int j = 0; j < rect_.height; ++j)
		sourceY_[static_cast<std::size_t>(j)] =
			static_cast<int>((std::int64_t { 2 * j + 1 } * frameHeight) / (std::int64_t { 2 } * rect_.height));
}

const ImageView *DrmSink::packed(const ImageView &frame, ImageView &converted) noexcept
{
	const ImageView *src = &frame;
	if (frame.format == PixelFormat::Yuyv || frame.format == PixelFormat::Nv12) {
		if (frame.width > maxWidth_ || frame.height > maxHeight_) {
			error_.set("hdmi on %s: a %dx%d %s frame is larger than the %dx%d the sink was opened for", cardPath_.c_str(),
				   frame.width, frame.height, pixelFormatName(frame.format), maxWidth_, maxHeight_);
			return nullptr;
		}
		converted = packedView(bgr_.data(), PixelFormat::Bgr888, frame.width, frame.height);
		const bool planesOk = frame.format != PixelFormat::Nv12 || frame.planes[1] != nullptr;
		if (!planesOk || !convertImage(frame, converted)) {
			error_.set("hdmi on %s: cannot convert a %dx%d %s frame", cardPath_.c_str(), frame.width, frame.height,
				   pixelFormatName(frame.format));
			return nullptr;
		}
		src = &converted;
	}
	if (src->width != layoutWidth_ || src->height != layoutHeight_)
		layoutFor(src->width, src->height);
	return src;
}

void DrmSink::draw(const ImageView &src, int buffer) noexcept
{
	DrmDumbFramebuffer &fb = buffers_[buffer];
	if (drawn_[buffer] != rect_ && drawn_[buffer].width > 0)
		std::memset(fb.pixels(), 0, fb.sizeBytes());
	if (src.format == PixelFormat::Rgb888)
		scaleToXrgb<0, 2>(src, rect_, sourceXBytes_.data(), sourceY_.data(), fb.pixels(), fb.pitchBytes());
	else
		scaleToXrgb<2, 0>(src, rect_, sourceXBytes_.data(), sourceY_.data(), fb.pixels(), fb.pitchBytes());
	drawn_[buffer] = rect_;
}

bool DrmSink::write(const ImageView &frame) noexcept
{
	if (!fd_) {
		error_.set("hdmi on %s: not open", cardPath_.empty() ? kSearchedCardsText : cardPath_.c_str());
		return false;
	}
	if (frame.empty()) {
		error_.set("hdmi on %s: empty frame", cardPath_.c_str());
		return false;
	}
	// Both buffers are the display's while a flip is pending: the old one is scanned out until the
	// vertical blank, the new one from then on.
	if (flipPending_) {
		switch (waitForFlip(flipWaitMs_)) {
		case FlipWait::Done:
			break;
		case FlipWait::TimedOut:
			++framesDropped_;
			error_.set("hdmi on %s: frame dropped, the display has not taken the last one after %d ms", cardPath_.c_str(),
				   flipWaitMs_);
			return false;
		case FlipWait::Failed:
			return false;
		}
	}
	ImageView converted;
	const ImageView *src = packed(frame, converted);
	if (src == nullptr)
		return false;
	const int back = 1 - front_;
	std::uint32_t fbId = 0;
#if MOODCAM_HAVE_GL_SCANOUT
	if (gl_) {
		fbId = gl_->present(*src, rect_);
		if (fbId == 0) {
			error_.set("%s", gl_->lastError());
			return false;
		}
	}
#endif
	if (fbId == 0) {
		draw(*src, back);
		fbId = buffers_[back].fbId();
	}
	if (api_.pageFlip(fd_.get(), crtcId_, fbId) < 0) {
		const int error = errno;
#if MOODCAM_HAVE_GL_SCANOUT
		if (gl_)
			gl_->notFlipped();
#endif
		char text[128];
		if (error == EBUSY) {
			++framesDropped_;
			error_.set("hdmi on %s: frame dropped, drmModePageFlip: %s", cardPath_.c_str(),
				   drmErrnoText(error, text, sizeof(text)));
		} else {
			error_.set("drmModePageFlip on %s: %s", cardPath_.c_str(), drmErrnoText(error, text, sizeof(text)));
		}
		return false;
	}
	front_ = back;
	flipPending_ = true;
	++framesShown_;
	return true;
}

Status DrmSink::close()
{
	if (!fd_)
		return Status::ok();
	Status result;
	const auto note = [&result](Status status) {
		if (result.isOk())
			result = std::move(status);
	};
	// Removing a framebuffer the display is about to take would turn the display off instead.
	if (flipPending_)
		(void)waitForFlip(kMaxFlipWaitMs);
	flipPending_ = false;
	// Put back on our connector only: a console that was mirrored onto other connectors too stays
	// dark on those until its owner sets them again.
	if (crtcTaken_) {
		const DrmCrtcInfo &s = savedCrtc_;
		const int rc = s.modeValid ? api_.setCrtc(fd_.get(), s.id, s.fbId, s.x, s.y, &connectorId_, 1, &s.mode)
					   : api_.setCrtc(fd_.get(), s.id, 0, 0, 0, nullptr, 0, nullptr);
		if (rc < 0) {
			const int error = errno;
			note(drmStatus("drmModeSetCrtc", cardPath_, error, "putting back what the display showed before"));
		}
		crtcTaken_ = false;
	}
#if MOODCAM_HAVE_GL_SCANOUT
	gl_.reset(); // its framebuffers and GBM buffers, while the card is still open
#endif
	for (DrmDumbFramebuffer &fb : buffers_) {
		const int error = fb.reset();
		if (error != 0)
			note(drmStatus("freeing a framebuffer", cardPath_, error));
	}
	if (master_)
		(void)api_.dropMaster(fd_.get());
	master_ = false;
	if (fd_.reset() < 0) {
		const int error = errno;
		note(drmStatus("close", cardPath_, error));
	}
	savedCrtc_ = {};
	sourceXBytes_ = {};
	sourceY_ = {};
	bgr_ = {};
	layoutWidth_ = 0;
	layoutHeight_ = 0;
	drawn_[0] = drawn_[1] = {};
	front_ = 0;
	return result;
}

std::string DrmSink::summary() const
{
	return "hdmi on " + cardPath_ + ' ' + connectorName_ + ": frames shown " + std::to_string(framesShown_) + ", dropped " +
	       std::to_string(framesDropped_) + ", page flips completed " + std::to_string(flipsCompleted_);
}

std::string DrmSink::description() const
{
	std::string text = "hdmi on ";
	if (!fd_) {
		text += cardPath_.empty() ? std::string("the first of ") + kSearchedCardsText + " with a display" : cardPath_;
		text += " (not open)";
		return text;
	}
	text += cardPath_;
	text += ' ';
	text += connectorName_;
	text += ' ';
	text += sizeText(mode_.width, mode_.height);
	text += " @";
	text += std::to_string(mode_.refreshHz);
	text += " Hz";
#if MOODCAM_HAVE_GL_SCANOUT
	if (gl_)
		text += ", drawn by GLES on " + gl_->renderer() + ", " + gl_->framePath();
#endif
	return text;
}

} // namespace moodcam
