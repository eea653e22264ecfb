// The DRM/KMS sink against an in-memory KMS card: display choice, modeset and flips, pixels, stalls, cleanup.
#include "platform/drm/drm_sink.hpp"

#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <sys/mman.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <map>
#include <new>
#include <set>
#include <string>
#include <vector>

using namespace moodcam;

namespace {

constexpr std::uint32_t kConsoleFb = 77;

enum class Call { SetCrtc, PageFlip, Poll, HandleEvents, RmFb, Munmap, DestroyDumb, DropMaster, Close };

struct SetCrtcCall {
	std::uint32_t crtcId = 0;
	std::uint32_t fbId = 0;
	std::uint32_t x = 0;
	std::uint32_t y = 0;
	std::vector<std::uint32_t> connectors;
	bool hasMode = false;
	DrmMode mode;
};

// A KMS card in memory. Public fields script it and record what the sink did; dumb buffers are
// real memory, and a page flip completes when events are next handled (unless stallFlips).
class FakeDrm final : public DrmApi
{
public:
	std::string cardPath = "/dev/dri/card0";
	std::map<std::string, int> openErrors; // path -> errno of open()
	std::set<std::string> renderOnlyCards; // open, but have no KMS (drmModeGetResources: EOPNOTSUPP)
	std::vector<DrmConnectorInfo> connectors;
	std::vector<DrmEncoderInfo> encoders;
	std::vector<DrmCrtcInfo> crtcs; // live state: setCrtc and completed flips change it

	int setMasterError = 0;
	int getCrtcError = 0;
	int addFbError = 0;
	int addFbFailingCall = 0; // 1-based; 0: every call fails with addFbError (when set)
	int setCrtcError = 0;
	int pageFlipError = 0;
	bool stallFlips = false;
	std::uint32_t pitchPaddingBytes = 32; // so a sink that assumes width * 4 draws skewed

	// Records.
	int opens = 0, closes = 0, setMasterCalls = 0, dropMasterCalls = 0;
	int createDumbCalls = 0, destroyDumbCalls = 0, mmapCalls = 0, munmapCalls = 0, addFbCalls = 0, rmFbCalls = 0;
	int rmFbOfShownFb = 0; // framebuffers removed while a CRTC still showed them
	std::vector<std::uint32_t> addedFbs; // in the order they were added: [0] is the sink's buffer 0
	std::vector<DrmDumbBuffer> createdDumbs;
	std::vector<std::uint32_t> dumbSizes; // width, height of each create request, flattened
	std::vector<SetCrtcCall> setCrtcCalls;
	std::vector<std::uint32_t> flips; // the framebuffer of each accepted flip
	std::vector<int> pollTimeouts;
	std::vector<Call> log;

	FakeDrm()
	{
		// The per-frame records must not allocate inside the allocation test.
		flips.reserve(4096);
		pollTimeouts.reserve(4096);
		log.reserve(16384);
	}

	std::size_t openFds() const { return fds_.size(); }
	std::size_t liveFbs() const { return fbs_.size(); }
	std::size_t liveDumbs() const { return dumbs_.size(); }
	std::size_t liveMaps() const { return maps_.size(); }
	std::uint32_t pendingFb() const { return pendingFb_; }
	const DrmCrtcInfo *crtc(std::uint32_t id) const
	{
		for (const DrmCrtcInfo &c : crtcs)
			if (c.id == id)
				return &c;
		return nullptr;
	}

	// The XRGB8888 word at (x, y) of a framebuffer, read as the display would.
	std::uint32_t pixel(std::uint32_t fbId, int x, int y) const
	{
		const Fb &fb = fbs_.at(fbId);
		const Dumb &dumb = dumbs_.at(fb.handle);
		const auto *bytes = reinterpret_cast<const std::uint8_t *>(dumb.memory.data()) + static_cast<std::size_t>(y) * fb.pitch +
				    static_cast<std::size_t>(x) * 4;
		return std::uint32_t { bytes[0] } | std::uint32_t { bytes[1] } << 8 | std::uint32_t { bytes[2] } << 16 |
		       std::uint32_t { bytes[3] } << 24;
	}

	int open(const char *path) override
	{
		const auto error = openErrors.find(path);
		if (error != openErrors.end())
			return fail(error->second);
		if (cardPath != path && renderOnlyCards.count(path) == 0)
			return fail(ENOENT);
		++opens;
		const int fd = nextFd_++;
		fds_[fd] = path;
		return fd;
	}

	int close(int fd) override
	{
		if (fds_.erase(fd) == 0)
			return fail(EBADF);
		++closes;
		log.push_back(Call::Close);
		return 0;
	}

	int setMaster(int fd) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++setMasterCalls;
		return setMasterError != 0 ? fail(setMasterError) : 0;
	}

	int dropMaster(int fd) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++dropMasterCalls;
		log.push_back(Call::DropMaster);
		return 0;
	}

	int getResources(int fd, DrmResources &out) override
	{
		if (!valid(fd))
			return fail(EBADF);
		if (renderOnlyCards.count(fds_.at(fd)) != 0)
			return fail(EOPNOTSUPP);
		out = {};
		for (const DrmConnectorInfo &c : connectors)
			out.connectors.push_back(c.id);
		for (const DrmEncoderInfo &e : encoders)
			out.encoders.push_back(e.id);
		for (const DrmCrtcInfo &c : crtcs)
			out.crtcs.push_back(c.id);
		return 0;
	}

	int getConnector(int fd, std::uint32_t id, DrmConnectorInfo &out) override
	{
		if (!valid(fd))
			return fail(EBADF);
		for (const DrmConnectorInfo &c : connectors)
			if (c.id == id) {
				out = c;
				return 0;
			}
		return fail(ENOENT);
	}

	int getEncoder(int fd, std::uint32_t id, DrmEncoderInfo &out) override
	{
		if (!valid(fd))
			return fail(EBADF);
		for (const DrmEncoderInfo &e : encoders)
			if (e.id == id) {
				out = e;
				return 0;
			}
		return fail(ENOENT);
	}

	int getCrtc(int fd, std::uint32_t id, DrmCrtcInfo &out) override
	{
		if (!valid(fd))
			return fail(EBADF);
		if (getCrtcError != 0)
			return fail(getCrtcError);
		if (const DrmCrtcInfo *c = crtc(id)) {
			out = *c;
			return 0;
		}
		return fail(ENOENT);
	}

	int createDumb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t bitsPerPixel, DrmDumbBuffer &out) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++createDumbCalls;
		dumbSizes.push_back(width);
		dumbSizes.push_back(height);
		if (bitsPerPixel != 32 || width == 0 || height == 0)
			return fail(EINVAL);
		Dumb dumb;
		dumb.info.handle = nextHandle_++;
		dumb.info.pitchBytes = width * 4 + pitchPaddingBytes;
		dumb.info.sizeBytes = std::uint64_t { dumb.info.pitchBytes } * height;
		// Garbage, as fresh memory may be: the sink must paint its black itself.
		dumb.memory.assign(static_cast<std::size_t>((dumb.info.sizeBytes + 3) / 4), 0xa5a5a5a5u);
		dumb.offset = std::uint64_t { dumb.info.handle } << 32;
		out = dumb.info;
		createdDumbs.push_back(dumb.info);
		dumbs_[dumb.info.handle] = std::move(dumb);
		return 0;
	}

	int mapDumb(int fd, std::uint32_t handle, std::uint64_t &offset) override
	{
		if (!valid(fd))
			return fail(EBADF);
		const auto it = dumbs_.find(handle);
		if (it == dumbs_.end())
			return fail(ENOENT);
		offset = it->second.offset;
		return 0;
	}

	int destroyDumb(int fd, std::uint32_t handle) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++destroyDumbCalls;
		log.push_back(Call::DestroyDumb);
		return dumbs_.erase(handle) == 1 ? 0 : fail(ENOENT);
	}

	void *mmap(std::size_t length, int fd, std::uint64_t offset) override
	{
		++mmapCalls;
		if (!valid(fd)) {
			errno = EBADF;
			return MAP_FAILED;
		}
		for (auto &[handle, dumb] : dumbs_)
			if (dumb.offset == offset && length <= dumb.info.sizeBytes) {
				void *p = dumb.memory.data();
				maps_[p] = length;
				return p;
			}
		errno = EINVAL;
		return MAP_FAILED;
	}

	int munmap(void *addr, std::size_t length) override
	{
		++munmapCalls;
		log.push_back(Call::Munmap);
		const auto it = maps_.find(addr);
		if (it == maps_.end() || it->second != length)
			return fail(EINVAL);
		maps_.erase(it);
		return 0;
	}

	int addFb(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t depth, std::uint32_t bitsPerPixel,
		  std::uint32_t pitchBytes, std::uint32_t handle, std::uint32_t &fbId) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++addFbCalls;
		if (addFbError != 0 && (addFbFailingCall == 0 || addFbFailingCall == addFbCalls))
			return fail(addFbError);
		const auto dumb = dumbs_.find(handle);
		if (dumb == dumbs_.end())
			return fail(ENOENT);
		if (depth != 24 || bitsPerPixel != 32 || pitchBytes < width * 4 ||
		    std::uint64_t { pitchBytes } * height > dumb->second.info.sizeBytes)
			return fail(EINVAL);
		fbId = nextFb_++;
		fbs_[fbId] = { handle, width, height, pitchBytes };
		addedFbs.push_back(fbId);
		return 0;
	}

	int rmFb(int fd, std::uint32_t fbId) override
	{
		if (!valid(fd))
			return fail(EBADF);
		++rmFbCalls;
		log.push_back(Call::RmFb);
		for (const DrmCrtcInfo &c : crtcs)
			if (c.fbId == fbId)
				++rmFbOfShownFb;
		return fbs_.erase(fbId) == 1 ? 0 : fail(ENOENT);
	}

	int setCrtc(int fd, std::uint32_t crtcId, std::uint32_t fbId, std::uint32_t x, std::uint32_t y, const std::uint32_t *connectorIds,
		    int connectorCount, const DrmMode *mode) override
	{
		if (!valid(fd))
			return fail(EBADF);
		log.push_back(Call::SetCrtc);
		SetCrtcCall call { crtcId, fbId, x, y, {}, mode != nullptr, mode != nullptr ? *mode : DrmMode {} };
		for (int i = 0; i < connectorCount; ++i)
			call.connectors.push_back(connectorIds[i]);
		setCrtcCalls.push_back(call);
		if (setCrtcError != 0)
			return fail(setCrtcError);
		DrmCrtcInfo *c = mutableCrtc(crtcId);
		if (c == nullptr)
			return fail(ENOENT);
		if (fbId != 0 && fbId != kConsoleFb && fbs_.count(fbId) == 0)
			return fail(ENOENT);
		c->fbId = fbId;
		c->x = x;
		c->y = y;
		c->modeValid = mode != nullptr;
		c->mode = call.mode;
		return 0;
	}

	int pageFlip(int fd, std::uint32_t crtcId, std::uint32_t fbId) override
	{
		if (!valid(fd))
			return fail(EBADF);
		log.push_back(Call::PageFlip);
		if (pageFlipError != 0)
			return fail(pageFlipError);
		// Like the kernel: one flip at a time per CRTC.
		if (pendingFb_ != 0)
			return fail(EBUSY);
		if (fbs_.count(fbId) == 0 || mutableCrtc(crtcId) == nullptr)
			return fail(EINVAL);
		flips.push_back(fbId);
		pendingFb_ = fbId;
		pendingCrtc_ = crtcId;
		return 0;
	}

	int poll(int fd, int timeoutMs) override
	{
		if (!valid(fd))
			return fail(EBADF);
		log.push_back(Call::Poll);
		pollTimeouts.push_back(timeoutMs);
		return pendingFb_ != 0 && !stallFlips ? 1 : 0;
	}

	int handleEvents(int fd, int &flipsCompleted) override
	{
		if (!valid(fd))
			return fail(EBADF);
		log.push_back(Call::HandleEvents);
		flipsCompleted = 0;
		if (pendingFb_ != 0 && !stallFlips) {
			mutableCrtc(pendingCrtc_)->fbId = pendingFb_;
			pendingFb_ = 0;
			flipsCompleted = 1;
		}
		return 0;
	}

private:
	struct Dumb {
		DrmDumbBuffer info;
		std::vector<std::uint32_t> memory; // words, so the sink's pixel rows are aligned as in a real map
		std::uint64_t offset = 0;
	};
	struct Fb {
		std::uint32_t handle = 0, width = 0, height = 0, pitch = 0;
	};

	static int fail(int error)
	{
		errno = error;
		return -1;
	}
	bool valid(int fd) const { return fds_.count(fd) != 0; }
	DrmCrtcInfo *mutableCrtc(std::uint32_t id)
	{
		for (DrmCrtcInfo &c : crtcs)
			if (c.id == id)
				return &c;
		return nullptr;
	}

	std::map<int, std::string> fds_;
	std::map<std::uint32_t, Dumb> dumbs_;
	std::map<std::uint32_t, Fb> fbs_;
	std::map<void *, std::size_t> maps_;
	int nextFd_ = 100;
	std::uint32_t nextHandle_ = 1;
	std::uint32_t nextFb_ = 200;
	std::uint32_t pendingFb_ = 0;
	std::uint32_t pendingCrtc_ = 0;
};

// Timings derived from the size, so two modes of one size but different rates still differ.
DrmMode makeMode(int width, int height, int hz, bool preferred = false)
{
	DrmMode m;
	m.width = width;
	m.height = height;
	m.refreshHz = hz;
	m.preferred = preferred;
	m.name = std::to_string(width) + "x" + std::to_string(height);
	DrmModeTiming &t = m.timing;
	t.htotal = static_cast<std::uint16_t>(width + 280);
	t.hsyncStart = static_cast<std::uint16_t>(width + 88);
	t.hsyncEnd = static_cast<std::uint16_t>(width + 132);
	t.vtotal = static_cast<std::uint16_t>(height + 45);
	t.vsyncStart = static_cast<std::uint16_t>(height + 4);
	t.vsyncEnd = static_cast<std::uint16_t>(height + 9);
	t.clockKhz = static_cast<std::uint32_t>(std::uint64_t { t.htotal } * t.vtotal * static_cast<std::uint64_t>(hz) / 1000);
	t.flags = 0x5; // +hsync +vsync
	t.type = 0x40; // DRM_MODE_TYPE_DRIVER
	return m;
}

const DrmMode kConsoleMode = makeMode(1920, 1080, 60, true);

// The console's state on the CRTC: an odd origin, so a restore that drops it shows.
DrmCrtcInfo consoleCrtc(std::uint32_t id)
{
	DrmCrtcInfo c;
	c.id = id;
	c.fbId = kConsoleFb;
	c.x = 5;
	c.y = 7;
	c.modeValid = true;
	c.mode = kConsoleMode;
	return c;
}

DrmConnectorInfo connector(std::uint32_t id, std::uint32_t type, std::uint32_t typeId, bool connected, std::uint32_t encoder,
			   std::vector<DrmMode> modes)
{
	DrmConnectorInfo c;
	c.id = id;
	c.type = type;
	c.typeId = typeId;
	c.connected = connected;
	c.encoderId = 0;
	c.encoders = { encoder };
	c.modes = std::move(modes);
	return c;
}

// One HDMI-A-1 (connector 31, encoder 41) driven by CRTC 51 showing the console; CRTC 52 is idle.
void scriptHdmi(FakeDrm &drm, std::vector<DrmMode> modes, bool connected = true)
{
	drm.connectors = { connector(31, kDrmConnectorHdmiA, 1, connected, 41, std::move(modes)) };
	drm.connectors[0].encoderId = 41;
	drm.encoders = { { 41, 51, 0b11 } };
	drm.crtcs = { consoleCrtc(51), { 52, 0, 0, 0, false, {} } };
}

constexpr std::uint32_t xrgb(std::uint8_t r, std::uint8_t g, std::uint8_t b)
{
	return std::uint32_t { r } << 16 | std::uint32_t { g } << 8 | b;
}

// Every pixel its own colour: B = 0x10 + x, G = 0x40 + y, R = 0x80 + 16 x + y.
OwnedImage bgrFrame(int width, int height, PixelFormat format = PixelFormat::Bgr888)
{
	OwnedImage image(format, width, height);
	const int ri = format == PixelFormat::Rgb888 ? 0 : 2;
	for (int y = 0; y < height; ++y) {
		std::uint8_t *row = image.view().row(0, y);
		for (int x = 0; x < width; ++x) {
			row[3 * x + 2 - ri] = static_cast<std::uint8_t>(0x10 + x);
			row[3 * x + 1] = static_cast<std::uint8_t>(0x40 + y);
			row[3 * x + ri] = static_cast<std::uint8_t>(0x80 + 16 * x + y);
		}
	}
	return image;
}

// The word a BGR / RGB frame's pixel (x, y) becomes.
std::uint32_t wordOf(const ImageView &frame, int x, int y)
{
	std::uint8_t rgb[3];
	pixelRgb(frame, x, y, rgb);
	return xrgb(rgb[0], rgb[1], rgb[2]);
}

Status openSink(DrmSink &sink, double fps = 30.0) { return sink.open({ 64, 48, fps }); }

} // namespace

TEST(DrmSink, PrefersAConnectedHdmiConnectorOverDisconnectedAndOtherOnes)
{
	FakeDrm drm;
	drm.connectors = {
		connector(30, kDrmConnectorDisplayPort, 1, true, 40, { makeMode(1280, 720, 60, true) }),
		connector(31, kDrmConnectorHdmiA, 1, false, 41, {}),
		connector(32, kDrmConnectorHdmiA, 2, true, 42, { makeMode(8, 4, 60, true) }),
	};
	drm.encoders = { { 40, 0, 0b01 }, { 41, 0, 0b01 }, { 42, 0, 0b10 } };
	drm.crtcs = { consoleCrtc(51), consoleCrtc(52) };
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_TRUE(st.isOk()) << st.message();

	EXPECT_EQ(sink.connectorName(), "HDMI-A-2");
	ASSERT_EQ(drm.setCrtcCalls.size(), 1u);
	EXPECT_EQ(drm.setCrtcCalls[0].connectors, std::vector<std::uint32_t> { 32 });
	// Encoder 42 can only take the second CRTC.
	EXPECT_EQ(drm.setCrtcCalls[0].crtcId, 52u);
	EXPECT_EQ(sink.description(), "hdmi on /dev/dri/card0 HDMI-A-2 8x4 @60 Hz");
}

TEST(DrmSink, TakesAnyConnectedConnectorWhenNoHdmiIsConnected)
{
	FakeDrm drm;
	drm.connectors = {
		connector(31, kDrmConnectorHdmiA, 1, false, 41, {}),
		connector(30, kDrmConnectorDisplayPort, 1, true, 40, { makeMode(16, 8, 60, true) }),
	};
	drm.encoders = { { 40, 0, 0b01 }, { 41, 0, 0b01 } };
	drm.crtcs = { consoleCrtc(51) };
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_TRUE(st.isOk()) << st.message();
	EXPECT_EQ(sink.connectorName(), "DP-1");
	ASSERT_EQ(drm.setCrtcCalls.size(), 1u);
	EXPECT_EQ(drm.setCrtcCalls[0].connectors, std::vector<std::uint32_t> { 30 });
	EXPECT_EQ(drm.setCrtcCalls[0].crtcId, 51u);
}

TEST(DrmSink, TakesThePreferredModeElseTheLargestAndFastest)
{
	FakeDrm drm;
	const std::vector<DrmMode> modes = { makeMode(1280, 720, 60), makeMode(1920, 1080, 60, true), makeMode(3840, 2160, 30) };
	scriptHdmi(drm, modes);
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	EXPECT_EQ(sink.mode(), modes[1]);
	ASSERT_EQ(drm.setCrtcCalls.size(), 1u);
	EXPECT_TRUE(drm.setCrtcCalls[0].hasMode);
	EXPECT_EQ(drm.setCrtcCalls[0].mode, modes[1]);
	EXPECT_EQ(drm.dumbSizes, (std::vector<std::uint32_t> { 1920, 1080, 1920, 1080 }));
	ASSERT_TRUE(sink.close().isOk());

	FakeDrm unpreferred;
	const std::vector<DrmMode> plain = { makeMode(1280, 720, 60), makeMode(1920, 1080, 50), makeMode(1920, 1080, 60),
					     makeMode(800, 600, 75) };
	scriptHdmi(unpreferred, plain);
	DrmSink other("/dev/dri/card0", unpreferred);
	ASSERT_TRUE(openSink(other).isOk());
	EXPECT_EQ(other.mode(), plain[2]);
	ASSERT_EQ(unpreferred.setCrtcCalls.size(), 1u);
	EXPECT_EQ(unpreferred.setCrtcCalls[0].mode, plain[2]);
}

TEST(DrmSink, KeepsTheCrtcThatAlreadyDrivesTheConnector)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.encoders[0].crtcId = 52; // both CRTCs possible; the console runs on the second
	drm.crtcs[1] = consoleCrtc(52);
	drm.crtcs[0] = { 51, 0, 0, 0, false, {} };
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	ASSERT_EQ(drm.setCrtcCalls.size(), 1u);
	EXPECT_EQ(drm.setCrtcCalls[0].crtcId, 52u);
}

TEST(DrmSink, SearchesTheCardsForOneWithADisplay)
{
	FakeDrm drm;
	drm.cardPath = "/dev/dri/card1";
	drm.renderOnlyCards = { "/dev/dri/card0" };
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("", drm);
	EXPECT_EQ(sink.description(), "hdmi on the first of /dev/dri/card0..card3 with a display (not open)");
	const Status st = openSink(sink);
	ASSERT_TRUE(st.isOk()) << st.message();
	EXPECT_EQ(sink.cardPath(), "/dev/dri/card1");
	EXPECT_EQ(drm.opens, 2);
	EXPECT_EQ(drm.openFds(), 1u); // card0 closed again
	EXPECT_EQ(sink.description(), "hdmi on /dev/dri/card1 HDMI-A-1 8x4 @60 Hz");
}

TEST(DrmSink, NamesTheCardsWhenNoDisplayIsConnected)
{
	FakeDrm drm;
	drm.cardPath = "/dev/dri/card1";
	drm.renderOnlyCards = { "/dev/dri/card0" };
	scriptHdmi(drm, {}, false);
	drm.connectors.push_back(connector(30, kDrmConnectorDisplayPort, 1, false, 41, {}));
	DrmSink sink("", drm);
	const Status st = openSink(sink);
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::NotFound);
	EXPECT_EQ(st.message(),
		  "no DRM card with a connected display (looked at /dev/dri/card0..card3): "
		  "drmModeGetResources on /dev/dri/card0: Operation not supported (not a display controller: a render-only GPU?); "
		  "DRM card /dev/dri/card1: no connected display (HDMI-A-1 disconnected, DP-1 disconnected; is the cable plugged in?)");
	EXPECT_EQ(drm.opens, 2);
	EXPECT_EQ(drm.openFds(), 0u);
	EXPECT_EQ(drm.createDumbCalls, 0);
	EXPECT_TRUE(drm.setCrtcCalls.empty());
	EXPECT_FALSE(sink.write(bgrFrame(4, 2).view()));
	EXPECT_STREQ(sink.lastError(), "hdmi on /dev/dri/card0..card3: not open");
}

TEST(DrmSink, NamesTheProblemOfAGivenCard)
{
	FakeDrm drm;
	scriptHdmi(drm, {}, false);
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	EXPECT_EQ(st.message(), "DRM card /dev/dri/card0: no connected display (HDMI-A-1 disconnected; is the cable plugged in?)");

	FakeDrm noModes;
	scriptHdmi(noModes, {}, true);
	DrmSink quiet("/dev/dri/card0", noModes);
	const Status sq = openSink(quiet);
	EXPECT_EQ(sq.code(), StatusCode::NotFound);
	EXPECT_EQ(sq.message(), "DRM card /dev/dri/card0: HDMI-A-1 is connected but offers no modes (is the display switched on?)");

	FakeDrm missing;
	DrmSink absent("/dev/dri/card3", missing);
	const Status sm = openSink(absent);
	EXPECT_EQ(sm.code(), StatusCode::NotFound);
	EXPECT_EQ(sm.message(), "open on /dev/dri/card3: No such file or directory (is a KMS display driver loaded, e.g. "
				"dtoverlay=vc4-kms-v3d on a Raspberry Pi?)");
	EXPECT_EQ(noModes.openFds() + drm.openFds(), 0u);
}

TEST(DrmSink, SaysWhenNoCrtcCanDriveTheConnector)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.connectors[0].encoderId = 0;
	drm.encoders[0] = { 41, 0, 0 };
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::Unavailable);
	EXPECT_EQ(st.message(), "DRM card /dev/dri/card0: no CRTC can drive HDMI-A-1 (1 encoders, 2 CRTCs)");
	EXPECT_EQ(drm.createDumbCalls, 0);
	EXPECT_TRUE(drm.setCrtcCalls.empty());
	EXPECT_EQ(drm.openFds(), 0u);
}

TEST(DrmSink, HintsAtTheGroupsWhenTheCardIsNotAccessible)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.openErrors["/dev/dri/card0"] = EACCES;
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "open on /dev/dri/card0: Permission denied (is this user in group 'video'/'render'?)");

	drm.openErrors["/dev/dri/card1"] = EACCES;
	DrmSink search("", drm);
	const Status ss = openSink(search);
	EXPECT_EQ(ss.message(), "no DRM card with a connected display (looked at /dev/dri/card0..card3): "
				"open on /dev/dri/card0: Permission denied (is this user in group 'video'/'render'?); "
				"open on /dev/dri/card1: Permission denied (is this user in group 'video'/'render'?)");
	EXPECT_EQ(drm.opens, 0);
}

TEST(DrmSink, NamesAFailingIoctlAndFreesWhatOpenMade)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.addFbError = EINVAL;
	drm.addFbFailingCall = 2;
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::InvalidArgument);
	EXPECT_EQ(st.message(), "drmModeAddFB on /dev/dri/card0: Invalid argument");
	EXPECT_EQ(drm.createDumbCalls, 2);
	EXPECT_EQ(drm.destroyDumbCalls, 2);
	EXPECT_EQ(drm.mmapCalls, 2);
	EXPECT_EQ(drm.munmapCalls, 2);
	EXPECT_EQ(drm.rmFbCalls, 1);
	EXPECT_EQ(drm.liveFbs() + drm.liveDumbs() + drm.liveMaps() + drm.openFds(), 0u);
	EXPECT_TRUE(drm.setCrtcCalls.empty()); // the display was never touched, so nothing to put back
	EXPECT_FALSE(sink.isOpen());
}

TEST(DrmSink, SaysWhenAnotherProgramHoldsTheDisplay)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.setMasterError = EBUSY;
	drm.setCrtcError = EACCES;
	DrmSink sink("/dev/dri/card0", drm);
	const Status st = openSink(sink);
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(),
		  "drmModeSetCrtc on /dev/dri/card0: Permission denied (another program, a desktop or a kiosk, is showing on this "
		  "display: stop it first)");
	EXPECT_EQ(drm.setCrtcCalls.size(), 1u); // no restore of a CRTC that was never taken
	EXPECT_EQ(drm.dropMasterCalls, 0);
	EXPECT_EQ(drm.liveFbs() + drm.liveDumbs() + drm.liveMaps() + drm.openFds(), 0u);
}

TEST(DrmSink, ShowsBlackByModesetThenFlipsFramesBetweenTheTwoBuffers)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink, 30.0).isOk());
	ASSERT_EQ(drm.addedFbs.size(), 2u);
	const std::uint32_t fb0 = drm.addedFbs[0], fb1 = drm.addedFbs[1];
	ASSERT_EQ(drm.setCrtcCalls.size(), 1u);
	const SetCrtcCall &set = drm.setCrtcCalls[0];
	EXPECT_EQ(set.crtcId, 51u);
	EXPECT_EQ(set.fbId, fb0);
	EXPECT_EQ(set.x, 0u);
	EXPECT_EQ(set.y, 0u);
	EXPECT_EQ(set.connectors, std::vector<std::uint32_t> { 31 });
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x)
			ASSERT_EQ(drm.pixel(fb0, x, y), 0u) << x << "," << y;
	EXPECT_TRUE(drm.flips.empty());

	const OwnedImage frame = bgrFrame(8, 4);
	for (int i = 0; i < 5; ++i)
		ASSERT_TRUE(sink.write(frame.view())) << i << ": " << sink.lastError();
	EXPECT_EQ(drm.flips, (std::vector<std::uint32_t> { fb1, fb0, fb1, fb0, fb1 }));
	EXPECT_EQ(drm.setCrtcCalls.size(), 1u);
	EXPECT_EQ(sink.framesShown(), 5);
	EXPECT_EQ(sink.framesDropped(), 0);
	// The last flip is still pending: only the four waited for have completed.
	EXPECT_EQ(sink.flipsCompleted(), 4);
	// Writes 2..5 each waited for the flip before; one frame at 30 fps is 34 ms, rounded up.
	EXPECT_EQ(sink.flipWaitMs(), 34);
	EXPECT_EQ(drm.pollTimeouts, (std::vector<int> { 34, 34, 34, 34 }));
}

TEST(DrmSink, ScalesA4x2BgrFrameOntoAn8x4DisplayPixelForPixel)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage frame = bgrFrame(4, 2);
	ASSERT_TRUE(sink.write(frame.view())) << sink.lastError();
	const std::uint32_t fb = drm.flips.at(0);
	EXPECT_EQ(sink.frameRect(), (DrmSinkRect { 0, 0, 8, 4 }));
	// Chosen words by hand: frame (0, 0) is B 0x10 G 0x40 R 0x80; frame (3, 1) is B 0x13 G 0x41 R 0xb1.
	EXPECT_EQ(drm.pixel(fb, 0, 0), 0x00804010u);
	EXPECT_EQ(drm.pixel(fb, 1, 1), 0x00804010u);
	EXPECT_EQ(drm.pixel(fb, 2, 0), 0x00904011u);
	EXPECT_EQ(drm.pixel(fb, 7, 3), 0x00b14113u);
	EXPECT_EQ(drm.pixel(fb, 6, 2), 0x00b14113u);
	EXPECT_EQ(drm.pixel(fb, 0, 2), 0x00814110u);
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x)
			EXPECT_EQ(drm.pixel(fb, x, y), wordOf(frame.view(), x / 2, y / 2)) << x << "," << y;
}

TEST(DrmSink, LetterboxesAWideFrameAndPillarboxesATallOne)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 8, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage wide = bgrFrame(4, 2);
	ASSERT_TRUE(sink.write(wide.view())) << sink.lastError();
	const std::uint32_t fb = drm.flips.at(0);
	EXPECT_EQ(sink.frameRect(), (DrmSinkRect { 0, 2, 8, 4 }));
	for (int y = 0; y < 8; ++y)
		for (int x = 0; x < 8; ++x) {
			const bool bar = y < 2 || y >= 6;
			EXPECT_EQ(drm.pixel(fb, x, y), bar ? 0u : wordOf(wide.view(), x / 2, (y - 2) / 2)) << x << "," << y;
		}

	FakeDrm flat;
	scriptHdmi(flat, { makeMode(8, 4, 60, true) });
	DrmSink other("/dev/dri/card0", flat);
	ASSERT_TRUE(openSink(other).isOk());
	const OwnedImage tall = bgrFrame(2, 4);
	ASSERT_TRUE(other.write(tall.view())) << other.lastError();
	EXPECT_EQ(other.frameRect(), (DrmSinkRect { 3, 0, 2, 4 }));
	const std::uint32_t ffb = flat.flips.at(0);
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x) {
			const bool bar = x < 3 || x >= 5;
			EXPECT_EQ(flat.pixel(ffb, x, y), bar ? 0u : wordOf(tall.view(), x - 3, y)) << x << "," << y;
		}
}

TEST(DrmSink, PutsA16By9FrameOnA4By3DisplayWithBarsTopAndBottom)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(64, 48, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage frame = bgrFrame(32, 18);
	ASSERT_TRUE(sink.write(frame.view())) << sink.lastError();
	EXPECT_EQ(sink.frameRect(), (DrmSinkRect { 0, 6, 64, 36 }));
	const std::uint32_t fb = drm.flips.at(0);
	int barPixels = 0, picturePixels = 0;
	for (int y = 0; y < 48; ++y)
		for (int x = 0; x < 64; ++x) {
			const std::uint32_t word = drm.pixel(fb, x, y);
			if (y < 6 || y >= 42) {
				barPixels += word == 0u;
			} else {
				picturePixels += word == wordOf(frame.view(), x / 2, (y - 6) / 2);
			}
		}
	EXPECT_EQ(barPixels, 2 * 6 * 64);
	EXPECT_EQ(picturePixels, 36 * 64);
}

TEST(DrmSink, DownscalesBySamplingPixelCentres)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(4, 2, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage frame = bgrFrame(8, 4);
	ASSERT_TRUE(sink.write(frame.view())) << sink.lastError();
	const std::uint32_t fb = drm.flips.at(0);
	for (int y = 0; y < 2; ++y)
		for (int x = 0; x < 4; ++x)
			EXPECT_EQ(drm.pixel(fb, x, y), wordOf(frame.view(), 2 * x + 1, 2 * y + 1)) << x << "," << y;
}

TEST(DrmSink, ShowsRgbYuyvAndNv12Frames)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(sink.open({ 8, 4, 30 }).isOk());

	const OwnedImage rgb = bgrFrame(8, 4, PixelFormat::Rgb888);
	ASSERT_TRUE(sink.write(rgb.view())) << sink.lastError();
	EXPECT_EQ(drm.pixel(drm.flips.at(0), 3, 1), 0x00b14113u);
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x)
			EXPECT_EQ(drm.pixel(drm.flips.at(0), x, y), wordOf(rgb.view(), x, y)) << x << "," << y;

	const OwnedImage bgr = bgrFrame(8, 4);
	for (PixelFormat format : { PixelFormat::Yuyv, PixelFormat::Nv12 }) {
		OwnedImage yuv(format, 8, 4);
		ASSERT_TRUE(convertImage(bgr.view(), yuv.view()));
		OwnedImage expected(PixelFormat::Bgr888, 8, 4);
		ASSERT_TRUE(convertImage(yuv.view(), expected.view()));
		ASSERT_TRUE(sink.write(yuv.view())) << sink.lastError();
		const std::uint32_t fb = drm.flips.back();
		int same = 0;
		for (int y = 0; y < 4; ++y)
			for (int x = 0; x < 8; ++x)
				same += drm.pixel(fb, x, y) == wordOf(expected.view(), x, y);
		EXPECT_EQ(same, 32) << pixelFormatName(format);
	}

	// The conversion buffer holds the opened size; a bigger YUV frame is refused, not overrun.
	const OwnedImage big(PixelFormat::Yuyv, 16, 4);
	EXPECT_FALSE(sink.write(big.view()));
	EXPECT_STREQ(sink.lastError(), "hdmi on /dev/dri/card0: a 16x4 yuyv frame is larger than the 8x4 the sink was opened for");
	EXPECT_EQ(drm.flips.size(), 3u);
}

TEST(DrmSink, ClearsTheOldPictureWhenTheFrameShapeChanges)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage full = bgrFrame(8, 4);
	ASSERT_TRUE(sink.write(full.view()));
	ASSERT_TRUE(sink.write(full.view()));
	const OwnedImage square = bgrFrame(4, 4);
	ASSERT_TRUE(sink.write(square.view())) << sink.lastError();
	ASSERT_EQ(drm.flips.size(), 3u);
	const std::uint32_t fb = drm.flips[2];
	ASSERT_EQ(fb, drm.flips[0]); // the buffer that held the full-width picture
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x) {
			const bool bar = x < 2 || x >= 6;
			EXPECT_EQ(drm.pixel(fb, x, y), bar ? 0u : wordOf(square.view(), x - 2, y)) << x << "," << y;
		}
}

TEST(DrmSink, DropsFramesWhileAFlipIsStalledInsteadOfWaitingForIt)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink, 30.0).isOk());
	const std::uint32_t fb0 = drm.addedFbs[0], fb1 = drm.addedFbs[1];
	const OwnedImage first = bgrFrame(8, 4);
	ASSERT_TRUE(sink.write(first.view()));
	ASSERT_EQ(drm.pendingFb(), fb1);

	drm.stallFlips = true;
	OwnedImage second(PixelFormat::Bgr888, 8, 4);
	std::fill(second.data(), second.data() + second.bytes().size(), std::uint8_t { 0x33 });
	EXPECT_FALSE(sink.write(second.view()));
	EXPECT_FALSE(sink.write(second.view()));
	EXPECT_EQ(sink.framesDropped(), 2);
	EXPECT_EQ(sink.framesShown(), 1);
	EXPECT_STREQ(sink.lastError(), "hdmi on /dev/dri/card0: frame dropped, the display has not taken the last one after 34 ms");
	EXPECT_EQ(drm.flips.size(), 1u);
	// Bounded: two finite waits of one frame each, never the infinite poll(-1).
	EXPECT_EQ(drm.pollTimeouts, (std::vector<int> { 34, 34 }));
	// Neither buffer was drawn over: one is on screen, the other on its way there.
	EXPECT_EQ(drm.pixel(fb0, 3, 1), 0u);
	EXPECT_EQ(drm.pixel(fb1, 3, 1), wordOf(first.view(), 3, 1));

	drm.stallFlips = false;
	ASSERT_TRUE(sink.write(second.view())) << sink.lastError();
	EXPECT_EQ(drm.flips, (std::vector<std::uint32_t> { fb1, fb0 }));
	EXPECT_EQ(drm.pixel(fb0, 3, 1), xrgb(0x33, 0x33, 0x33));
	EXPECT_EQ(sink.framesShown(), 2);
	EXPECT_EQ(sink.framesDropped(), 2);
	EXPECT_EQ(sink.flipsCompleted(), 1);
	EXPECT_EQ(sink.summary(), "hdmi on /dev/dri/card0 HDMI-A-1: frames shown 2, dropped 2, page flips completed 1");
}

TEST(DrmSink, CountsAFlipTheKernelRefusesAsBusyAsADrop)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	drm.pageFlipError = EBUSY;
	EXPECT_FALSE(sink.write(bgrFrame(8, 4).view()));
	EXPECT_EQ(sink.framesDropped(), 1);
	EXPECT_STREQ(sink.lastError(), "hdmi on /dev/dri/card0: frame dropped, drmModePageFlip: Device or resource busy");
	drm.pageFlipError = EINVAL;
	EXPECT_FALSE(sink.write(bgrFrame(8, 4).view()));
	EXPECT_EQ(sink.framesDropped(), 1);
	EXPECT_STREQ(sink.lastError(), "drmModePageFlip on /dev/dri/card0: Invalid argument");
	drm.pageFlipError = 0;
	EXPECT_TRUE(sink.write(bgrFrame(8, 4).view())) << sink.lastError();
	EXPECT_EQ(drm.flips, std::vector<std::uint32_t> { drm.addedFbs[1] });
}

TEST(DrmSink, CloseRestoresTheSavedCrtcExactlyAndFreesEverything)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	const DrmCrtcInfo before = drm.crtcs[0];
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	const OwnedImage frame = bgrFrame(8, 4);
	for (int i = 0; i < 3; ++i)
		ASSERT_TRUE(sink.write(frame.view()));
	ASSERT_NE(drm.pendingFb(), 0u);
	const std::size_t logBefore = drm.log.size();

	ASSERT_TRUE(sink.close().isOk());
	EXPECT_EQ(drm.pendingFb(), 0u); // the last flip was waited for
	ASSERT_EQ(drm.setCrtcCalls.size(), 2u);
	const SetCrtcCall &restore = drm.setCrtcCalls[1];
	EXPECT_EQ(restore.crtcId, 51u);
	EXPECT_EQ(restore.fbId, kConsoleFb);
	EXPECT_EQ(restore.x, 5u);
	EXPECT_EQ(restore.y, 7u);
	EXPECT_EQ(restore.connectors, std::vector<std::uint32_t> { 31 });
	EXPECT_TRUE(restore.hasMode);
	EXPECT_EQ(restore.mode, kConsoleMode);
	EXPECT_EQ(drm.crtcs[0], before);

	// Wait, restore, then free: a framebuffer removed while shown would blank the display.
	const std::vector<Call> closing(drm.log.begin() + static_cast<std::ptrdiff_t>(logBefore), drm.log.end());
	EXPECT_EQ(closing, (std::vector<Call> { Call::Poll, Call::HandleEvents, Call::SetCrtc, Call::RmFb, Call::Munmap, Call::DestroyDumb,
						Call::RmFb, Call::Munmap, Call::DestroyDumb, Call::DropMaster, Call::Close }));
	EXPECT_EQ(drm.rmFbOfShownFb, 0);
	EXPECT_EQ(drm.rmFbCalls, drm.addFbCalls);
	EXPECT_EQ(drm.destroyDumbCalls, drm.createDumbCalls);
	EXPECT_EQ(drm.munmapCalls, drm.mmapCalls);
	EXPECT_EQ(drm.rmFbCalls, 2);
	EXPECT_EQ(drm.liveFbs() + drm.liveDumbs() + drm.liveMaps() + drm.openFds(), 0u);
	EXPECT_EQ(drm.dropMasterCalls, drm.setMasterCalls);
	EXPECT_EQ(drm.closes, drm.opens);
	EXPECT_EQ(sink.description(), "hdmi on /dev/dri/card0 (not open)");

	const std::size_t logAfter = drm.log.size();
	EXPECT_TRUE(sink.close().isOk());
	EXPECT_EQ(drm.log.size(), logAfter);
	EXPECT_FALSE(sink.write(frame.view()));
	EXPECT_STREQ(sink.lastError(), "hdmi on /dev/dri/card0: not open");
}

TEST(DrmSink, ClosingTurnsACrtcThatWasOffOffAgain)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	drm.connectors[0].encoderId = 0;
	drm.crtcs[0] = { 51, 0, 0, 0, false, {} };
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	ASSERT_TRUE(sink.write(bgrFrame(8, 4).view()));
	ASSERT_TRUE(sink.close().isOk());
	ASSERT_EQ(drm.setCrtcCalls.size(), 2u);
	const SetCrtcCall &restore = drm.setCrtcCalls[1];
	EXPECT_EQ(restore.crtcId, 51u);
	EXPECT_EQ(restore.fbId, 0u);
	EXPECT_TRUE(restore.connectors.empty());
	EXPECT_FALSE(restore.hasMode);
	EXPECT_FALSE(drm.crtcs[0].modeValid);
	EXPECT_EQ(drm.liveFbs() + drm.liveDumbs() + drm.liveMaps() + drm.openFds(), 0u);
}

TEST(DrmSink, ReopeningStartsOver)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(8, 4, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(openSink(sink).isOk());
	ASSERT_TRUE(sink.write(bgrFrame(8, 4).view()));
	ASSERT_TRUE(openSink(sink).isOk());
	EXPECT_EQ(drm.openFds(), 1u);
	EXPECT_EQ(drm.liveFbs(), 2u);
	EXPECT_EQ(drm.liveDumbs(), 2u);
	EXPECT_EQ(drm.setCrtcCalls.size(), 3u); // open, restore, open
	EXPECT_EQ(drm.setCrtcCalls[2].fbId, drm.addedFbs[2]);
	EXPECT_EQ(sink.framesShown(), 0);
}

TEST(DrmSink, WritesWithoutHeapAllocations)
{
	FakeDrm drm;
	scriptHdmi(drm, { makeMode(64, 36, 60, true) });
	DrmSink sink("/dev/dri/card0", drm);
	ASSERT_TRUE(sink.open({ 32, 18, 30 }).isOk());
	const OwnedImage bgr = bgrFrame(32, 18);
	const OwnedImage small = bgrFrame(16, 16);
	OwnedImage yuyv(PixelFormat::Yuyv, 32, 18);
	OwnedImage nv12(PixelFormat::Nv12, 32, 18);
	ASSERT_TRUE(convertImage(bgr.view(), yuyv.view()));
	ASSERT_TRUE(convertImage(bgr.view(), nv12.view()));
	const ImageView frames[] = { bgr.view(), yuyv.view(), nv12.view(), small.view() };
	for (const ImageView &f : frames)
		ASSERT_TRUE(sink.write(f)) << sink.lastError();

	int written = 0;
	const long before = test::allocationCount();
	for (int i = 0; i < 400; ++i)
		written += sink.write(frames[i % 4]) ? 1 : 0;
	EXPECT_EQ(test::allocationCount() - before, 0);
	EXPECT_EQ(written, 400);
	EXPECT_EQ(drm.flips.size(), 404u);
}
