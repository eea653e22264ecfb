// sd_notify end to end: the messages arrive on an AF_UNIX datagram socket named by NOTIFY_SOCKET;
// READY=1 once frames flow, WATCHDOG=1 while they flow and none while the loop is stalled.
#include "firmware/frame_loop.hpp"
#include "firmware/service_monitor.hpp"
#include "platform/api/clock.hpp"
#include "platform/fake/recording_notifier.hpp"
#include "platform/fake/recording_sink.hpp"
#if MOODCAM_HAVE_SYSTEMD
#include "platform/systemd/sd_notifier.hpp"
#endif

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

namespace moodcam {
namespace {

using Clock = std::chrono::steady_clock;

// An abstract-namespace datagram socket and a thread that timestamps what arrives.
class NotifySocket
{
public:
	NotifySocket()
	{
		fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
		name_ = "moodcam-notify-test-" + std::to_string(::getpid());
		sockaddr_un addr {};
		addr.sun_family = AF_UNIX;
		std::memcpy(addr.sun_path + 1, name_.data(), name_.size()); // sun_path[0] = 0: abstract
		ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr *>(&addr), offsetof(sockaddr_un, sun_path) + 1 + name_.size()) == 0;
		timeval tv { 0, 50'000 };
		::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
		reader_ = std::thread([this] { read(); });
	}
	~NotifySocket()
	{
		stop_ = true;
		reader_.join();
		::close(fd_);
	}
	bool ok() const { return ok_; }
	std::string env() const { return "@" + name_; }
	std::vector<std::pair<Clock::time_point, std::string>> messages()
	{
		std::lock_guard<std::mutex> lock(mutex_);
		return messages_;
	}

private:
	void read()
	{
		char buf[512];
		while (!stop_) {
			const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
			if (n > 0) {
				std::lock_guard<std::mutex> lock(mutex_);
				messages_.push_back({ Clock::now(), std::string(buf, static_cast<std::size_t>(n)) });
			}
		}
	}
	int fd_ = -1;
	bool ok_ = false;
	std::string name_;
	std::atomic<bool> stop_ { false };
	std::thread reader_;
	std::mutex mutex_;
	std::vector<std::pair<Clock::time_point, std::string>> messages_;
};

// 100 FPS for 0.5 s, then stalled (timeouts) for 1.2 s, then 0.5 s of frames again.
class StallingCamera final : public CameraSource
{
public:
	Status open() override
	{
		info_ = { 64, 48, 100.0, true, -1, "stalling test camera" };
		start_ = Clock::now();
		return {};
	}
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &) noexcept override
	{
		const double t = std::chrono::duration<double>(Clock::now() - start_).count();
		if (t > 2.2)
			return ReadResult::End;
		if (t > 0.5 && t < 1.7) {
			if (!stallStarted_)
				stallStart_ = Clock::now(), stallStarted_ = true;
			std::this_thread::sleep_for(std::chrono::milliseconds(20));
			return ReadResult::Timeout;
		}
		if (stallStarted_ && !stallEnded_)
			stallEnd_ = Clock::now(), stallEnded_ = true;
		std::this_thread::sleep_for(std::chrono::milliseconds(10));
		return ReadResult::Frame;
	}
	const char *lastError() const noexcept override { return ""; }

	Clock::time_point stallStart_, stallEnd_;
	bool stallStarted_ = false, stallEnded_ = false;

private:
	SourceInfo info_;
	Clock::time_point start_;
};

class ServiceWatchdog : public ::testing::Test
{
protected:
	void SetUp() override
	{
#if !MOODCAM_HAVE_SYSTEMD
		GTEST_SKIP() << "built without libsystemd (MOODCAM_WITH_SYSTEMD)";
#endif
		ASSERT_TRUE(socket_.ok()) << "cannot bind an abstract AF_UNIX socket";
		::setenv("NOTIFY_SOCKET", socket_.env().c_str(), 1);
		::setenv("WATCHDOG_USEC", "200000", 1);
		::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
	}
	NotifySocket socket_;
};

#if MOODCAM_HAVE_SYSTEMD
TEST_F(ServiceWatchdog, MessagesArriveVerbatim)
{
	auto n = makeSdNotifier();
	ASSERT_NE(n, nullptr);
	EXPECT_EQ(n->watchdogIntervalNs(), 200'000'000);
	n->ready();
	n->watchdog();
	n->status("29.9 fps, expression happy, face tracked");
	n->stopping();
	std::this_thread::sleep_for(std::chrono::milliseconds(200));
	const auto m = socket_.messages();
	ASSERT_EQ(m.size(), 4u);
	EXPECT_EQ(m[0].second, "READY=1");
	EXPECT_EQ(m[1].second, "WATCHDOG=1");
	EXPECT_EQ(m[2].second, "STATUS=29.9 fps, expression happy, face tracked");
	EXPECT_EQ(m[3].second, "STOPPING=1");
}

TEST_F(ServiceWatchdog, NoNotifySocketMeansNoNotifier)
{
	::unsetenv("NOTIFY_SOCKET");
	EXPECT_EQ(makeSdNotifier(), nullptr);
}

TEST_F(ServiceWatchdog, PingsOnlyWhileFramesFlow)
{
	StallingCamera camera;
	ASSERT_TRUE(camera.open());
	Pipeline pipeline;
	NullSink sink;
	SteadyClock clock;
	FrameLoop loop(camera, pipeline, sink, clock);
	FrameLoopSettings s;
	s.dropWhenBehind = true;
	s.maxConsecutiveSourceErrors = 1000;
	ASSERT_TRUE(loop.configure(s));
	auto notifier = makeSdNotifier();
	ASSERT_NE(notifier, nullptr);
	RecordingHealthLog log;
	Controls controls;
	ServiceMonitor monitor(*notifier, log, loop, controls, { 10.0, 1.0 });
	ASSERT_TRUE(loop.addObserver(&monitor));
	ASSERT_TRUE(loop.run());
	std::this_thread::sleep_for(std::chrono::milliseconds(150));
	ASSERT_TRUE(camera.stallStarted_ && camera.stallEnded_);

	int ready = 0, before = 0, during = 0, after = 0;
	const auto quietFrom = camera.stallStart_ + std::chrono::milliseconds(30); // a frame already in flight
	for (const auto &[at, msg] : socket_.messages()) {
		if (msg == "READY=1")
			++ready;
		if (msg != "WATCHDOG=1")
			continue;
		if (at < quietFrom)
			++before;
		else if (at < camera.stallEnd_)
			++during;
		else
			++after;
	}
	EXPECT_EQ(ready, 1);
	EXPECT_GE(before, 3); // 0.5 s of frames at a 100 ms ping period (slack for a slow start)
	EXPECT_EQ(during, 0) << "the watchdog was fed while no frame flowed";
	EXPECT_GE(after, 2);
}
#endif

} // namespace
} // namespace moodcam
