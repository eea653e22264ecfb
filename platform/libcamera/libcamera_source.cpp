// libcamera 0.0.3: CameraManager → Camera → one VideoRecording stream (NV12) → requests cycling.
#include "platform/libcamera/libcamera_source.hpp"

#include "core/base/color_convert.hpp"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

namespace moodcam {

using namespace libcamera;

namespace {
constexpr unsigned kMaxSide = 8192;
}

struct LibcameraSource::Impl {
	LibcameraSettings settings;
	SourceInfo info;
	ErrorText error;
	std::unique_ptr<CameraManager> manager;
	std::shared_ptr<Camera> camera;
	std::unique_ptr<CameraConfiguration> config;
	std::unique_ptr<FrameBufferAllocator> allocator;
	Stream *stream = nullptr;
	std::vector<std::unique_ptr<Request>> requests;
	std::map<const FrameBuffer *, ImageView> views; // each buffer's NV12 planes, mapped once
	std::vector<std::pair<void *, std::size_t>> mappings;
	unsigned stride = 0;
	bool acquired = false, started = false;

	// Completed requests, handed from libcamera's thread to read(); capacity = bufferCount.
	std::mutex mutex;
	std::condition_variable ready;
	std::vector<Request *> done;
	bool disconnected = false;
	std::atomic<bool> interrupted { false };

	void onCompleted(Request *r)
	{
		std::lock_guard<std::mutex> lock(mutex);
		done.push_back(r);
		ready.notify_one();
	}
	void onDisconnected()
	{
		std::lock_guard<std::mutex> lock(mutex);
		disconnected = true;
		ready.notify_one();
	}

	~Impl()
	{
		if (started)
			camera->stop();
		requests.clear();
		for (auto &[addr, len] : mappings)
			munmap(addr, len);
		if (allocator && stream)
			allocator->free(stream);
		allocator.reset();
		if (acquired)
			camera->release();
		camera.reset();
		if (manager)
			manager->stop();
	}
};

LibcameraSource::LibcameraSource(const LibcameraSettings &settings) : impl_(std::make_unique<Impl>()) { impl_->settings = settings; }
LibcameraSource::~LibcameraSource() = default;

const SourceInfo &LibcameraSource::info() const noexcept { return impl_->info; }
std::int64_t LibcameraSource::lastTimestampNs() const noexcept { return -1; }
const char *LibcameraSource::lastError() const noexcept { return impl_->error.c_str(); }

void LibcameraSource::interrupt() noexcept
{
	impl_->interrupted.store(true);
	impl_->ready.notify_all();
}

Status LibcameraSource::open()
{
	Impl &m = *impl_;
	const LibcameraSettings &s = m.settings;
	m.manager = std::make_unique<CameraManager>();
	if (int r = m.manager->start(); r < 0)
		return unavailable("libcamera: camera manager failed to start: " + std::string(strerror(-r)));
	const auto cameras = m.manager->cameras();
	if (cameras.empty())
		return notFound("libcamera: no camera found (0 cameras)");
	if (s.camera.empty()) {
		m.camera = cameras.front();
	} else if (s.camera.find_first_not_of("0123456789") == std::string::npos) {
		const std::size_t index = std::stoul(s.camera);
		if (index >= cameras.size())
			return notFound("libcamera: camera index " + s.camera + " is out of range (" + std::to_string(cameras.size()) +
					" cameras)");
		m.camera = cameras[index];
	} else {
		m.camera = m.manager->get(s.camera);
		if (!m.camera)
			return notFound("libcamera: no camera with id '" + s.camera + "'");
	}
	const std::string name = "camera '" + m.camera->id() + "'";
	if (m.camera->acquire() < 0)
		return unavailable(name + ": in use by another program");
	m.acquired = true;

	m.config = m.camera->generateConfiguration({ StreamRole::VideoRecording });
	if (!m.config || m.config->empty())
		return unavailable(name + ": no video stream configuration");
	StreamConfiguration &sc = m.config->at(0);
	sc.pixelFormat = formats::NV12;
	sc.size = Size(static_cast<unsigned>(s.width), static_cast<unsigned>(s.height));
	sc.bufferCount = static_cast<unsigned>(s.bufferCount);
	// validate() may adjust the size to the nearest the camera gives; that size is kept, and the
	// pipeline fits it to the asked one (input.fit).
	const CameraConfiguration::Status v = m.config->validate();
	if (v == CameraConfiguration::Invalid || sc.pixelFormat != formats::NV12 || sc.size.width == 0 || sc.size.height == 0 ||
	    sc.size.width > kMaxSide || sc.size.height > kMaxSide || sc.size.width % 2 != 0 || sc.size.height % 2 != 0)
		return invalidArgument(name + ": cannot give " + std::to_string(s.width) + "x" + std::to_string(s.height) +
				       " NV12 (it offers " + sc.toString() + ")");
	const int width = static_cast<int>(sc.size.width), height = static_cast<int>(sc.size.height);
	if (m.camera->configure(m.config.get()) < 0)
		return unavailable(name + ": configure failed");
	m.stream = sc.stream();
	m.stride = sc.stride;

	m.allocator = std::make_unique<FrameBufferAllocator>(m.camera);
	if (m.allocator->allocate(m.stream) < 0)
		return unavailable(name + ": cannot allocate buffers");
	for (const std::unique_ptr<FrameBuffer> &buffer : m.allocator->buffers(m.stream)) {
		// NV12: the Y and UV planes, often in one dmabuf at two offsets; map each fd once.
		const auto &planes = buffer->planes();
		if (planes.empty())
			return unavailable(name + ": a buffer without planes");
		std::map<int, std::uint8_t *> mapped;
		std::size_t span = 0;
		for (const FrameBuffer::Plane &p : planes)
			span = std::max<std::size_t>(span, p.offset + p.length);
		std::uint8_t *base[2] = { nullptr, nullptr };
		for (std::size_t i = 0; i < planes.size() && i < 2; ++i) {
			const int fd = planes[i].fd.get();
			if (!mapped.count(fd)) {
				void *addr = mmap(nullptr, span, PROT_READ, MAP_SHARED, fd, 0);
				if (addr == MAP_FAILED)
					return unavailable(name + ": cannot map a frame buffer: " + strerror(errno));
				m.mappings.push_back({ addr, span });
				mapped[fd] = static_cast<std::uint8_t *>(addr);
			}
			base[i] = mapped[fd] + planes[i].offset;
		}
		ImageView view;
		view.format = PixelFormat::Nv12;
		view.width = width;
		view.height = height;
		view.planes[0] = base[0];
		view.planes[1] = planes.size() > 1 ? base[1] : base[0] + static_cast<std::size_t>(m.stride) * height;
		view.strides[0] = view.strides[1] = m.stride;
		m.views[buffer.get()] = view;

		std::unique_ptr<Request> request = m.camera->createRequest();
		if (!request || request->addBuffer(m.stream, buffer.get()) < 0)
			return unavailable(name + ": cannot create a request");
		m.requests.push_back(std::move(request));
	}
	m.done.reserve(m.requests.size());
	m.camera->requestCompleted.connect(&m, &Impl::onCompleted);
	m.camera->disconnected.connect(&m, &Impl::onDisconnected);

	ControlList controls(m.camera->controls());
	const std::int64_t frameUs = static_cast<std::int64_t>(1e6 / s.fps);
	controls.set(controls::FrameDurationLimits, Span<const std::int64_t, 2>({ frameUs, frameUs }));
	if (m.camera->start(&controls) < 0)
		return unavailable(name + ": cannot start streaming");
	m.started = true;
	for (std::unique_ptr<Request> &r : m.requests)
		m.camera->queueRequest(r.get());

	m.info = { width,
		   height,
		   s.fps,
		   true,
		   -1,
		   "libcamera " + name + " " + std::to_string(width) + "x" + std::to_string(height) + " NV12 @" +
			   std::to_string(static_cast<int>(s.fps)) + " fps" };
	return {};
}

ReadResult LibcameraSource::read(const ImageView &dst) noexcept
{
	Impl &m = *impl_;
	Request *request = nullptr;
	{
		std::unique_lock<std::mutex> lock(m.mutex);
		const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(m.settings.timeoutMs);
		while (m.done.empty() && !m.disconnected && !m.interrupted.load())
			if (m.ready.wait_until(lock, deadline) == std::cv_status::timeout)
				break;
		if (m.disconnected) {
			m.error.set("camera '%s' was disconnected", m.camera ? m.camera->id().c_str() : "?");
			return ReadResult::Error;
		}
		if (m.done.empty())
			return ReadResult::Timeout;
		request = m.done.front();
		m.done.erase(m.done.begin()); // at most bufferCount entries, capacity reserved
	}
	ReadResult result = ReadResult::Frame;
	FrameBuffer *buffer = request->findBuffer(m.stream);
	if (request->status() != Request::RequestComplete || !buffer) {
		m.error.set("camera '%s': a request was cancelled", m.camera->id().c_str());
		result = ReadResult::Error;
	} else if (const auto view = m.views.find(buffer); view == m.views.end() || !convertImage(view->second, dst)) {
		m.error.set("camera '%s': frame buffer is %dx%d, the camera gives %dx%d", m.camera->id().c_str(), dst.width, dst.height,
			    m.info.width, m.info.height);
		result = ReadResult::Error;
	}
	// The sensor timestamp is on libcamera's clock, not the loop's: the loop stamps the frame.
	request->reuse(Request::ReuseBuffers);
	m.camera->queueRequest(request);
	return result;
}

} // namespace moodcam
