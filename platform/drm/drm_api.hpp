// The few libdrm and kernel calls the KMS sink makes, behind an interface that speaks plain C++ data.
#pragma once

#include "core/base/status.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace moodcam {

// DRM_MODE_CONNECTOR_* values the sink chooses by (drm_api.cpp checks them against libdrm).
inline constexpr std::uint32_t kDrmConnectorDisplayPort = 10;
inline constexpr std::uint32_t kDrmConnectorHdmiA = 11;
inline constexpr std::uint32_t kDrmConnectorHdmiB = 12;

// The kernel's timings of a mode besides its size, rate and preferred flag. The sink never looks
// inside; it only hands a mode back as it got it, so the saved mode is restored exactly.
struct DrmModeTiming {
	std::uint32_t clockKhz = 0;
	std::uint16_t hsyncStart = 0, hsyncEnd = 0, htotal = 0, hskew = 0;
	std::uint16_t vsyncStart = 0, vsyncEnd = 0, vtotal = 0, vscan = 0;
	std::uint32_t flags = 0; // DRM_MODE_FLAG_*
	std::uint32_t type = 0; // DRM_MODE_TYPE_* bits other than PREFERRED

	bool operator==(const DrmModeTiming &) const = default;
};

struct DrmMode {
	int width = 0;
	int height = 0;
	int refreshHz = 0;
	bool preferred = false; // what the display's EDID asks for
	std::string name; // "1920x1080"
	DrmModeTiming timing;

	bool operator==(const DrmMode &) const = default;
};

// Where a frame lands on the display, in display pixels (row 0 at the top).
struct DrmSinkRect {
	int x = 0;
	int y = 0;
	int width = 0;
	int height = 0;

	bool operator==(const DrmSinkRect &) const = default;
};

struct DrmResources {
	std::vector<std::uint32_t> connectors;
	std::vector<std::uint32_t> encoders;
	// Order matters: bit i of an encoder's possibleCrtcs means crtcs[i].
	std::vector<std::uint32_t> crtcs;
};

struct DrmConnectorInfo {
	std::uint32_t id = 0;
	std::uint32_t type = 0; // DRM_MODE_CONNECTOR_*
	std::uint32_t typeId = 0; // the 1 of "HDMI-A-1"
	bool connected = false; // DRM_MODE_CONNECTED; "unknown" counts as not connected
	std::uint32_t encoderId = 0; // the encoder driving it now, 0 for none
	std::vector<std::uint32_t> encoders; // the encoders that could
	std::vector<DrmMode> modes;
};

struct DrmEncoderInfo {
	std::uint32_t id = 0;
	std::uint32_t crtcId = 0; // the CRTC feeding it now, 0 for none
	std::uint32_t possibleCrtcs = 0; // bit i: DrmResources::crtcs[i]
};

// What a CRTC shows now: what the sink saves at open() and puts back at close().
struct DrmCrtcInfo {
	std::uint32_t id = 0;
	std::uint32_t fbId = 0;
	std::uint32_t x = 0;
	std::uint32_t y = 0;
	bool modeValid = false;
	DrmMode mode;

	bool operator==(const DrmCrtcInfo &) const = default;
};

struct DrmDumbBuffer {
	std::uint32_t handle = 0;
	std::uint32_t pitchBytes = 0;
	std::uint64_t sizeBytes = 0;
};

// Every call returns 0 (open: a descriptor; poll: the number of ready descriptors) on success and
// -1 with errno set on failure, whatever convention libdrm uses underneath; mmap returns MAP_FAILED.
// Pure virtual so a fake that forgets a call cannot fall through to the real kernel.
class DrmApi
{
public:
	virtual ~DrmApi();

	// O_RDWR | O_CLOEXEC.
	virtual int open(const char *path) = 0;
	virtual int close(int fd) = 0;
	virtual int setMaster(int fd) = 0;
	virtual int dropMaster(int fd) = 0;

	virtual int getResources(int fd, DrmResources &out) = 0;
	virtual int getConnector(int fd, std::uint32_t connectorId, DrmConnectorInfo &out) = 0;
	virtual int getEncoder(int fd, std::uint32_t encoderId, DrmEncoderInfo &out) = 0;
	virtual int getCrtc(int fd, std::uint32_t crtcId, DrmCrtcInfo &out) = 0;

	virtual int createDumb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t bitsPerPixel, DrmDumbBuffer &out) = 0;
	// The offset to mmap() the buffer at.
	virtual int mapDumb(int fd, std::uint32_t handle, std::uint64_t &offset) = 0;
	virtual int destroyDumb(int fd, std::uint32_t handle) = 0;
	// drmPrimeHandleToFD: the buffer as a dmabuf (close-on-exec, read-write) another device can import.
	virtual int exportDmabuf(int fd, std::uint32_t handle, int &dmabufFd)
	{
		(void)fd;
		(void)handle;
		dmabufFd = -1;
		errno = ENOSYS;
		return -1;
	}
	// PROT_READ | PROT_WRITE, MAP_SHARED.
	virtual void *mmap(std::size_t length, int fd, std::uint64_t offset) = 0;
	virtual int munmap(void *addr, std::size_t length) = 0;

	// drmModeAddFB: depth 24, 32 bits per pixel is XRGB8888.
	virtual int addFb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t depth, std::uint32_t bitsPerPixel,
			  std::uint32_t pitchBytes, std::uint32_t handle, std::uint32_t &fbId) = 0;
	virtual int rmFb(int fd, std::uint32_t fbId) = 0;
	// mode null (with fbId 0 and no connectors) turns the CRTC off.
	virtual int setCrtc(int fd, std::uint32_t crtcId, std::uint32_t fbId, std::uint32_t x, std::uint32_t y,
			    const std::uint32_t *connectors, int connectorCount, const DrmMode *mode) = 0;
	// Asks for a completion event (DRM_MODE_PAGE_FLIP_EVENT), which handleEvents() then reports.
	virtual int pageFlip(int fd, std::uint32_t crtcId, std::uint32_t fbId) = 0;
	// Waits at most timeoutMs (never -1) for the card to have events; 0 when none came.
	virtual int poll(int fd, int timeoutMs) = 0;
	// Reads the events that are ready (call only after poll() said so: it blocks otherwise) and
	// reports how many page flips they completed.
	virtual int handleEvents(int fd, int &flipsCompleted) = 0;
};

// libdrm and the real kernel. Calls interrupted by a signal are retried (close() excepted).
DrmApi &systemDrmApi();

// Owns a card descriptor opened through a DrmApi and closes it through the same layer.
class DrmFd
{
public:
	DrmFd() = default;
	DrmFd(DrmApi &api, int fd) noexcept : api_(&api), fd_(fd) {}
	~DrmFd() { (void)reset(); }
	DrmFd(const DrmFd &) = delete;
	DrmFd &operator=(const DrmFd &) = delete;
	DrmFd(DrmFd &&other) noexcept : api_(std::exchange(other.api_, nullptr)), fd_(std::exchange(other.fd_, -1)) {}
	DrmFd &operator=(DrmFd &&other) noexcept
	{
		if (this != &other) {
			(void)reset();
			api_ = std::exchange(other.api_, nullptr);
			fd_ = std::exchange(other.fd_, -1);
		}
		return *this;
	}

	int get() const noexcept { return fd_; }
	explicit operator bool() const noexcept { return fd_ >= 0; }
	// Closes now: close()'s result (errno set on -1), or 0 when nothing was owned.
	int reset() noexcept
	{
		if (fd_ < 0)
			return 0;
		return api_->close(std::exchange(fd_, -1));
	}

private:
	DrmApi *api_ = nullptr;
	int fd_ = -1;
};

// A dumb buffer of XRGB8888 pixels, mapped, and registered as a framebuffer. Move-only; the card
// descriptor must outlive it.
class DrmDumbFramebuffer
{
public:
	DrmDumbFramebuffer() = default;
	~DrmDumbFramebuffer() { (void)reset(); }
	DrmDumbFramebuffer(const DrmDumbFramebuffer &) = delete;
	DrmDumbFramebuffer &operator=(const DrmDumbFramebuffer &) = delete;
	DrmDumbFramebuffer(DrmDumbFramebuffer &&other) noexcept { take(other); }
	DrmDumbFramebuffer &operator=(DrmDumbFramebuffer &&other) noexcept
	{
		if (this != &other) {
			(void)reset();
			take(other);
		}
		return *this;
	}

	// Creates, maps and adds the framebuffer; on failure holds nothing. Errors name cardPath.
	Status create(DrmApi &api, int fd, int width, int height, const std::string &cardPath);
	// Removes the framebuffer, unmaps, destroys the buffer, in that order. 0, or the first errno.
	int reset() noexcept;

	explicit operator bool() const noexcept { return fbId_ != 0; }
	std::uint32_t fbId() const noexcept { return fbId_; }
	std::uint32_t handle() const noexcept { return handle_; }
	std::uint8_t *pixels() const noexcept { return pixels_; }
	std::size_t pitchBytes() const noexcept { return pitchBytes_; }
	std::size_t sizeBytes() const noexcept { return sizeBytes_; }

private:
	void take(DrmDumbFramebuffer &other) noexcept
	{
		api_ = std::exchange(other.api_, nullptr);
		fd_ = std::exchange(other.fd_, -1);
		handle_ = std::exchange(other.handle_, 0);
		fbId_ = std::exchange(other.fbId_, 0);
		pixels_ = std::exchange(other.pixels_, nullptr);
		pitchBytes_ = std::exchange(other.pitchBytes_, 0);
		sizeBytes_ = std::exchange(other.sizeBytes_, 0);
	}

	DrmApi *api_ = nullptr;
	int fd_ = -1;
	std::uint32_t handle_ = 0; // 0 is never a GEM handle
	std::uint32_t fbId_ = 0;
	std::uint8_t *pixels_ = nullptr;
	std::size_t pitchBytes_ = 0;
	std::size_t sizeBytes_ = 0;
};

// "HDMI-A-1", "DP-2", the kernel's names; unknown types show their number ("connector-42-1").
std::string drmConnectorName(std::uint32_t type, std::uint32_t typeId);
// "drmModeSetCrtc on /dev/dri/card0: Permission denied", plus " (hint)" when hint is not empty, as
// a Status whose code fits the error (ENOENT / ENODEV: NotFound, EBUSY: Unavailable, EINVAL:
// InvalidArgument, else IoError).
Status drmStatus(const char *operation, const std::string &card, int error, const std::string &hint = {});
// The system's text for an errno value, into buffer if it needs one; for per-frame paths.
const char *drmErrnoText(int error, char *buffer, std::size_t size) noexcept;

} // namespace moodcam
