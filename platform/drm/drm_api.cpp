// libdrm behind DrmApi: its structs turned into plain data, its mixed error conventions into -1 and errno.
#include "platform/drm/drm_api.hpp"

#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <poll.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <cerrno>
#include <cstring>
#include <limits>

namespace moodcam {

static_assert(kDrmConnectorDisplayPort == DRM_MODE_CONNECTOR_DisplayPort);
static_assert(kDrmConnectorHdmiA == DRM_MODE_CONNECTOR_HDMIA);
static_assert(kDrmConnectorHdmiB == DRM_MODE_CONNECTOR_HDMIB);

DrmApi::~DrmApi() = default;

namespace {

// Most of xf86drmMode returns -errno, xf86drm's own calls -1 with errno; drmIoctl sets errno in
// both, so -1 keeps it and anything more negative names it.
int fromDrmResult(int rc) noexcept
{
	if (rc >= 0)
		return 0;
	if (rc != -1)
		errno = -rc;
	return -1;
}

// A libdrm getter that returned null: errno says why, except after a failed allocation inside it.
int nullResult() noexcept
{
	if (errno == 0)
		errno = ENOMEM;
	return -1;
}

DrmMode modeFromDrm(const drmModeModeInfo &m)
{
	DrmMode mode;
	mode.width = m.hdisplay;
	mode.height = m.vdisplay;
	mode.refreshHz = static_cast<int>(m.vrefresh);
	mode.preferred = (m.type & DRM_MODE_TYPE_PREFERRED) != 0;
	mode.name.assign(m.name, strnlen(m.name, sizeof(m.name)));
	DrmModeTiming &t = mode.timing;
	t.clockKhz = m.clock;
	t.hsyncStart = m.hsync_start;
	t.hsyncEnd = m.hsync_end;
	t.htotal = m.htotal;
	t.hskew = m.hskew;
	t.vsyncStart = m.vsync_start;
	t.vsyncEnd = m.vsync_end;
	t.vtotal = m.vtotal;
	t.vscan = m.vscan;
	t.flags = m.flags;
	t.type = m.type & ~static_cast<std::uint32_t>(DRM_MODE_TYPE_PREFERRED);
	return mode;
}

drmModeModeInfo modeToDrm(const DrmMode &mode) noexcept
{
	drmModeModeInfo m {};
	const DrmModeTiming &t = mode.timing;
	m.clock = t.clockKhz;
	m.hdisplay = static_cast<std::uint16_t>(mode.width);
	m.hsync_start = t.hsyncStart;
	m.hsync_end = t.hsyncEnd;
	m.htotal = t.htotal;
	m.hskew = t.hskew;
	m.vdisplay = static_cast<std::uint16_t>(mode.height);
	m.vsync_start = t.vsyncStart;
	m.vsync_end = t.vsyncEnd;
	m.vtotal = t.vtotal;
	m.vscan = t.vscan;
	m.vrefresh = static_cast<std::uint32_t>(mode.refreshHz);
	m.flags = t.flags;
	m.type = t.type | (mode.preferred ? static_cast<std::uint32_t>(DRM_MODE_TYPE_PREFERRED) : 0u);
	std::strncpy(m.name, mode.name.c_str(), sizeof(m.name) - 1);
	return m;
}

template <typename T> std::vector<std::uint32_t> idList(const T *ids, int count)
{
	if (ids == nullptr || count <= 0)
		return {};
	return { ids, ids + count };
}

// drmHandleEvent hands the flip handler only the user data given to drmModePageFlip, which the
// interface does not expose; the count of the drmHandleEvent call in progress lives here instead.
thread_local int *tFlipsCompleted = nullptr;

void onPageFlip(int, unsigned int, unsigned int, unsigned int, void *)
{
	if (tFlipsCompleted != nullptr)
		++*tFlipsCompleted;
}

class SystemDrmApi final : public DrmApi
{
public:
	int open(const char *path) override
	{
		return retryOnEintr([&] { return ::open(path, O_RDWR | O_CLOEXEC); });
	}
	// Never retried: Linux frees the descriptor even when close() reports EINTR.
	int close(int fd) override { return ::close(fd); }
	int setMaster(int fd) override { return fromDrmResult(drmSetMaster(fd)); }
	int dropMaster(int fd) override { return fromDrmResult(drmDropMaster(fd)); }

	int getResources(int fd, DrmResources &out) override
	{
		errno = 0;
		drmModeRes *res = drmModeGetResources(fd);
		if (res == nullptr)
			return nullResult();
		out.connectors = idList(res->connectors, res->count_connectors);
		out.encoders = idList(res->encoders, res->count_encoders);
		out.crtcs = idList(res->crtcs, res->count_crtcs);
		drmModeFreeResources(res);
		return 0;
	}

	int getConnector(int fd, std::uint32_t connectorId, DrmConnectorInfo &out) override
	{
		errno = 0;
		drmModeConnector *c = drmModeGetConnector(fd, connectorId);
		if (c == nullptr)
			return nullResult();
		out.id = c->connector_id;
		out.type = c->connector_type;
		out.typeId = c->connector_type_id;
		out.connected = c->connection == DRM_MODE_CONNECTED;
		out.encoderId = c->encoder_id;
		out.encoders = idList(c->encoders, c->count_encoders);
		out.modes.clear();
		for (int i = 0; c->modes != nullptr && i < c->count_modes; ++i)
			out.modes.push_back(modeFromDrm(c->modes[i]));
		drmModeFreeConnector(c);
		return 0;
	}

	int getEncoder(int fd, std::uint32_t encoderId, DrmEncoderInfo &out) override
	{
		errno = 0;
		drmModeEncoder *e = drmModeGetEncoder(fd, encoderId);
		if (e == nullptr)
			return nullResult();
		out.id = e->encoder_id;
		out.crtcId = e->crtc_id;
		out.possibleCrtcs = e->possible_crtcs;
		drmModeFreeEncoder(e);
		return 0;
	}

	int getCrtc(int fd, std::uint32_t crtcId, DrmCrtcInfo &out) override
	{
		errno = 0;
		drmModeCrtc *c = drmModeGetCrtc(fd, crtcId);
		if (c == nullptr)
			return nullResult();
		out.id = c->crtc_id;
		out.fbId = c->buffer_id;
		out.x = c->x;
		out.y = c->y;
		out.modeValid = c->mode_valid != 0;
		out.mode = out.modeValid ? modeFromDrm(c->mode) : DrmMode {};
		drmModeFreeCrtc(c);
		return 0;
	}

	int createDumb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t bitsPerPixel, DrmDumbBuffer &out) override
	{
		drm_mode_create_dumb request {};
		request.width = width;
		request.height = height;
		request.bpp = bitsPerPixel;
		if (drmIoctl(fd, DRM_IOCTL_MODE_CREATE_DUMB, &request) < 0)
			return -1;
		out.handle = request.handle;
		out.pitchBytes = request.pitch;
		out.sizeBytes = request.size;
		return 0;
	}

	int exportDmabuf(int fd, std::uint32_t handle, int &dmabufFd) override
	{
		dmabufFd = -1;
		const int rc = drmPrimeHandleToFD(fd, handle, DRM_CLOEXEC | DRM_RDWR, &dmabufFd);
		return rc < 0 ? -1 : 0;
	}

	int mapDumb(int fd, std::uint32_t handle, std::uint64_t &offset) override
	{
		drm_mode_map_dumb request {};
		request.handle = handle;
		if (drmIoctl(fd, DRM_IOCTL_MODE_MAP_DUMB, &request) < 0)
			return -1;
		offset = request.offset;
		return 0;
	}

	int destroyDumb(int fd, std::uint32_t handle) override
	{
		drm_mode_destroy_dumb request {};
		request.handle = handle;
		return drmIoctl(fd, DRM_IOCTL_MODE_DESTROY_DUMB, &request) < 0 ? -1 : 0;
	}

	void *mmap(std::size_t length, int fd, std::uint64_t offset) override
	{
		// The fake offsets of map_dumb start at 4 GiB on 64-bit kernels, out of reach of a 32-bit off_t.
		if (offset > static_cast<std::uint64_t>(std::numeric_limits<off_t>::max())) {
			errno = EOVERFLOW;
			return MAP_FAILED;
		}
		return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, static_cast<off_t>(offset));
	}

	int munmap(void *addr, std::size_t length) override { return ::munmap(addr, length); }

	int addFb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t depth, std::uint32_t bitsPerPixel,
		  std::uint32_t pitchBytes, std::uint32_t handle, std::uint32_t &fbId) override
	{
		return fromDrmResult(drmModeAddFB(fd, width, height, static_cast<std::uint8_t>(depth),
						  static_cast<std::uint8_t>(bitsPerPixel), pitchBytes, handle, &fbId));
	}

	int rmFb(int fd, std::uint32_t fbId) override { return fromDrmResult(drmModeRmFB(fd, fbId)); }

	int setCrtc(int fd, std::uint32_t crtcId, std::uint32_t fbId, std::uint32_t x, std::uint32_t y, const std::uint32_t *connectors,
		    int connectorCount, const DrmMode *mode) override
	{
		drmModeModeInfo info {};
		if (mode != nullptr)
			info = modeToDrm(*mode);
		// libdrm takes the list as non-const but only copies it into the ioctl argument.
		return fromDrmResult(drmModeSetCrtc(fd, crtcId, fbId, x, y, const_cast<std::uint32_t *>(connectors), connectorCount,
						    mode != nullptr ? &info : nullptr));
	}

	int pageFlip(int fd, std::uint32_t crtcId, std::uint32_t fbId) override
	{
		return fromDrmResult(drmModePageFlip(fd, crtcId, fbId, DRM_MODE_PAGE_FLIP_EVENT, nullptr));
	}

	// A retry waits the full timeout again; the callers' timeouts are a frame or so, where that is harmless.
	int poll(int fd, int timeoutMs) override
	{
		pollfd pfd {};
		pfd.fd = fd;
		pfd.events = POLLIN;
		return retryOnEintr([&] { return ::poll(&pfd, 1, timeoutMs < 0 ? 0 : timeoutMs); });
	}

	int handleEvents(int fd, int &flipsCompleted) override
	{
		flipsCompleted = 0;
		drmEventContext context {};
		context.version = 2;
		context.page_flip_handler = onPageFlip;
		tFlipsCompleted = &flipsCompleted;
		errno = 0;
		const int rc = drmHandleEvent(fd, &context);
		tFlipsCompleted = nullptr;
		if (rc != 0) {
			// A short read leaves errno as it was.
			if (errno == 0)
				errno = EIO;
			return -1;
		}
		return 0;
	}
};

const char *connectorTypeName(std::uint32_t type) noexcept
{
	switch (type) {
	case DRM_MODE_CONNECTOR_Unknown:
		return "Unknown";
	case DRM_MODE_CONNECTOR_VGA:
		return "VGA";
	case DRM_MODE_CONNECTOR_DVII:
		return "DVI-I";
	case DRM_MODE_CONNECTOR_DVID:
		return "DVI-D";
	case DRM_MODE_CONNECTOR_DVIA:
		return "DVI-A";
	case DRM_MODE_CONNECTOR_Composite:
		return "Composite";
	case DRM_MODE_CONNECTOR_SVIDEO:
		return "SVIDEO";
	case DRM_MODE_CONNECTOR_LVDS:
		return "LVDS";
	case DRM_MODE_CONNECTOR_Component:
		return "Component";
	case DRM_MODE_CONNECTOR_9PinDIN:
		return "DIN";
	case DRM_MODE_CONNECTOR_DisplayPort:
		return "DP";
	case DRM_MODE_CONNECTOR_HDMIA:
		return "HDMI-A";
	case DRM_MODE_CONNECTOR_HDMIB:
		return "HDMI-B";
	case DRM_MODE_CONNECTOR_TV:
		return "TV";
	case DRM_MODE_CONNECTOR_eDP:
		return "eDP";
	case DRM_MODE_CONNECTOR_VIRTUAL:
		return "Virtual";
	case DRM_MODE_CONNECTOR_DSI:
		return "DSI";
	case DRM_MODE_CONNECTOR_DPI:
		return "DPI";
	case DRM_MODE_CONNECTOR_WRITEBACK:
		return "Writeback";
	case DRM_MODE_CONNECTOR_SPI:
		return "SPI";
	case DRM_MODE_CONNECTOR_USB:
		return "USB";
	default:
		return nullptr;
	}
}

} // namespace

DrmApi &systemDrmApi()
{
	static SystemDrmApi api;
	return api;
}

Status DrmDumbFramebuffer::create(DrmApi &api, int fd, int width, int height, const std::string &cardPath)
{
	(void)reset();
	if (width <= 0 || height <= 0)
		return invalidArgument("DRM card " + cardPath + ": no framebuffer of " + std::to_string(width) + "x" +
				       std::to_string(height));
	DrmDumbFramebuffer fb;
	fb.api_ = &api;
	fb.fd_ = fd;
	const auto w = static_cast<std::uint32_t>(width);
	const auto h = static_cast<std::uint32_t>(height);

	DrmDumbBuffer dumb;
	if (api.createDumb(fd, w, h, 32, dumb) < 0) {
		const int error = errno;
		return drmStatus("DRM_IOCTL_MODE_CREATE_DUMB", cardPath, error);
	}
	fb.handle_ = dumb.handle;
	const std::uint64_t neededBytes = std::uint64_t { dumb.pitchBytes } * h;
	if (dumb.pitchBytes < w * 4 || dumb.pitchBytes % 4 != 0 || dumb.sizeBytes < neededBytes ||
	    dumb.sizeBytes > std::numeric_limits<std::size_t>::max())
		return internalError("DRM card " + cardPath + ": the driver made a " + std::to_string(width) + "x" +
				     std::to_string(height) + " XRGB8888 buffer of " + std::to_string(dumb.sizeBytes) +
				     " bytes with rows of " + std::to_string(dumb.pitchBytes) + " bytes");
	fb.pitchBytes_ = dumb.pitchBytes;
	fb.sizeBytes_ = static_cast<std::size_t>(dumb.sizeBytes);

	std::uint64_t offset = 0;
	if (api.mapDumb(fd, fb.handle_, offset) < 0) {
		const int error = errno;
		return drmStatus("DRM_IOCTL_MODE_MAP_DUMB", cardPath, error);
	}
	void *pixels = api.mmap(fb.sizeBytes_, fd, offset);
	if (pixels == MAP_FAILED) {
		const int error = errno;
		return drmStatus("mmap", cardPath, error);
	}
	fb.pixels_ = static_cast<std::uint8_t *>(pixels);

	std::uint32_t fbId = 0;
	if (api.addFb(fd, w, h, 24, 32, dumb.pitchBytes, fb.handle_, fbId) < 0) {
		const int error = errno;
		return drmStatus("drmModeAddFB", cardPath, error);
	}
	fb.fbId_ = fbId;
	*this = std::move(fb);
	return Status::ok();
}

int DrmDumbFramebuffer::reset() noexcept
{
	if (api_ == nullptr)
		return 0;
	int firstError = 0;
	const auto note = [&firstError](int rc) {
		if (rc < 0 && firstError == 0)
			firstError = errno;
	};
	if (fbId_ != 0)
		note(api_->rmFb(fd_, fbId_));
	if (pixels_ != nullptr)
		note(api_->munmap(pixels_, sizeBytes_));
	if (handle_ != 0)
		note(api_->destroyDumb(fd_, handle_));
	api_ = nullptr;
	fd_ = -1;
	handle_ = 0;
	fbId_ = 0;
	pixels_ = nullptr;
	pitchBytes_ = 0;
	sizeBytes_ = 0;
	return firstError;
}

std::string drmConnectorName(std::uint32_t type, std::uint32_t typeId)
{
	const char *name = connectorTypeName(type);
	const std::string typeText = name != nullptr ? std::string(name) : "connector-" + std::to_string(type);
	return typeText + "-" + std::to_string(typeId);
}

const char *drmErrnoText(int error, char *buffer, std::size_t size) noexcept { return errnoText(error, buffer, size); }

Status drmStatus(const char *operation, const std::string &card, int error, const std::string &hint)
{
	char buffer[128];
	std::string message = std::string(operation) + " on " + card + ": " + drmErrnoText(error, buffer, sizeof(buffer));
	if (!hint.empty())
		message += " (" + hint + ")";
	return { statusCodeForErrno(error), std::move(message) };
}

} // namespace moodcam
