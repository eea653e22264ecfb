// Frame loop. Three threads share the pool: capture fills slots, the pipeline edits them in place,
// the sink writes them out. Queues between them are bounded; see FrameLoopSettings for the drop policy.
#include "firmware/frame_loop.hpp"

#include <thread>

namespace moodcam {

namespace {
constexpr auto kPollTimeout = std::chrono::milliseconds(20); // how soon a thread notices a stop
constexpr int kMaxFrameSide = 4096;
} // namespace

FrameLoop::FrameLoop(CameraSource &source, Pipeline &pipeline, VideoSink &sink, Clock &clock)
	: source_(source), pipeline_(pipeline), sink_(sink), clock_(clock)
{}

Status FrameLoop::configure(const FrameLoopSettings &settings)
{
	if (settings.queueDepth < 1 || settings.queueDepth > FrameQueue::kMaxDepth)
		return invalidArgument("queue depth " + std::to_string(settings.queueDepth) + " is outside 1.." +
				       std::to_string(FrameQueue::kMaxDepth));
	if (pipeline_.outputDelay() > 1)
		return invalidArgument("pipeline delays frames by " + std::to_string(pipeline_.outputDelay()) +
				       "; the frame loop holds back at most 1");
	settings_ = settings;
	const SourceInfo &info = source_.info();
	if (info.width > kMaxFrameSide || info.height > kMaxFrameSide)
		return invalidArgument(info.description + ": frames of " + std::to_string(info.width) + "x" + std::to_string(info.height) +
				       " are larger than " + std::to_string(kMaxFrameSide) + "x" + std::to_string(kMaxFrameSide) +
				       " (set input.width/height or --size to scale them)");
	// Every slot that can be out at once: capture (1) + in-queue + pipeline (1 + the frame a
	// delaying stage holds back) + out-queue + sink (1). Drop-oldest keeps each queue within its
	// depth, so capture always finds a slot.
	const int slots = 2 * settings.queueDepth + 3 + pipeline_.outputDelay();
	return pool_.configure(settings.format, info.width, info.height, slots, settings.sideBySide).withContext("frame pool");
}

void FrameLoop::fail(const char *message) noexcept
{
	bool expected = false;
	if (failed_.compare_exchange_strong(expected, true))
		failure_.set("%s", message);
	requestStop();
}

void FrameLoop::captureThread() noexcept
{
	std::uint64_t sequence = 0;
	int consecutiveErrors = 0;
	while (!stopRequested()) {
		if (settings_.maxFrames > 0 && static_cast<std::int64_t>(sequence) >= settings_.maxFrames)
			break;
		FrameLease lease = pool_.acquire();
		if (!lease) { // not with the pool sized above; if a stage ever holds more, wait for a slot
			std::this_thread::sleep_for(std::chrono::milliseconds(1));
			continue;
		}
		Frame &frame = lease.frame();
		const std::int64_t start = clock_.nowNs();
		const ReadResult r = source_.read(frame.image);
		const std::int64_t end = clock_.nowNs();
		if (r == ReadResult::End)
			break;
		if (r == ReadResult::Timeout) {
			counters_.sourceTimeouts.fetch_add(1, std::memory_order_relaxed);
			continue;
		}
		if (r == ReadResult::Error) {
			counters_.sourceErrors.fetch_add(1, std::memory_order_relaxed);
			if (!settings_.dropWhenBehind || ++consecutiveErrors >= settings_.maxConsecutiveSourceErrors) {
				fail(source_.lastError());
				break;
			}
			continue;
		}
		consecutiveErrors = 0;
		captureTimes_.add(end - start);
		if (settings_.sideBySide)
			copyImage(frame.image, frame.original);
		frame.sequence = sequence++;
		const std::int64_t sensorNs = source_.lastTimestampNs();
		frame.captureNs = sensorNs >= 0 ? sensorNs : end;
		newestSequence_.store(static_cast<std::int64_t>(frame.sequence), std::memory_order_relaxed);
		if (counters_.framesIn.fetch_add(1, std::memory_order_relaxed) == 0)
			counters_.firstCaptureNs.store(frame.captureNs, std::memory_order_relaxed);
		if (settings_.dropWhenBehind) {
			counters_.dropped.fetch_add(inQueue_->pushDropOldest(std::move(lease)), std::memory_order_relaxed);
		} else if (!inQueue_->pushWait(std::move(lease))) {
			counters_.dropped.fetch_add(1, std::memory_order_relaxed);
			break;
		}
	}
	inQueue_->close();
}

void FrameLoop::sinkThread() noexcept
{
	FrameLease lease;
	int consecutiveErrors = 0;
	bool failing = false;
	for (;;) {
		const auto r = outQueue_->pop(lease, kPollTimeout);
		if (r == FrameQueue::PopResult::Closed)
			break;
		if (r == FrameQueue::PopResult::Timeout)
			continue;
		const std::int64_t start = clock_.nowNs();
		const bool ok = sink_.write(lease->whole.empty() ? lease->image : lease->whole);
		const std::int64_t end = clock_.nowNs();
		outputTimes_.add(end - start);
		if (ok != !failing && settings_.sinkTrouble != nullptr)
			settings_.sinkTrouble(settings_.sinkTroubleContext, ok ? nullptr : sink_.lastError());
		failing = !ok;
		if (!ok) {
			counters_.sinkErrors.fetch_add(1, std::memory_order_relaxed);
			counters_.dropped.fetch_add(1, std::memory_order_relaxed);
			if (!settings_.dropWhenBehind || ++consecutiveErrors >= settings_.maxConsecutiveSinkErrors)
				fail(sink_.lastError());
		} else {
			consecutiveErrors = 0;
			counters_.framesOut.fetch_add(1, std::memory_order_relaxed);
			counters_.lastOutputNs.store(end, std::memory_order_relaxed);
			latencies_.add(end - lease->captureNs);
			const std::int64_t age =
				newestSequence_.load(std::memory_order_relaxed) - static_cast<std::int64_t>(lease->sequence);
			if (age > counters_.maxAgeFrames.load(std::memory_order_relaxed))
				counters_.maxAgeFrames.store(age, std::memory_order_relaxed);
		}
		lease.reset();
	}
}

Status FrameLoop::run()
{
	if (pool_.capacity() == 0)
		return internalError("frame loop: run() before configure()");
	if (ran_)
		return internalError("frame loop: run() called twice");
	ran_ = true;
	FrameQueue inQueue(settings_.queueDepth), outQueue(settings_.queueDepth);
	inQueue_ = &inQueue;
	outQueue_ = &outQueue;

	std::thread capture([this] { captureThread(); });
	std::thread sink([this] { sinkThread(); });

	FrameLease lease, held; // held: the frame a delaying stage edits next pass (see FrameContext)
	const bool delaying = pipeline_.outputDelay() > 0;
	FrameContext ctx;
	bool interrupted = false;
	const auto send = [&](FrameLease &out) {
		if (settings_.dropWhenBehind)
			counters_.dropped.fetch_add(outQueue.pushDropOldest(std::move(out)), std::memory_order_relaxed);
		else if (!outQueue.pushWait(std::move(out)))
			counters_.dropped.fetch_add(1, std::memory_order_relaxed);
		out.reset();
	};
	for (;;) {
		// A read that blocks (a camera waiting for a frame) must not hold up a stop.
		if (!interrupted && stopRequested()) {
			source_.interrupt();
			interrupted = true;
		}
		const auto r = inQueue.pop(lease, kPollTimeout);
		if (r == FrameQueue::PopResult::Closed)
			break;
		if (r == FrameQueue::PopResult::Timeout)
			continue;
		ctx = FrameContext {};
		ctx.frame = &lease.frame();
		ctx.delayed = held ? &held.frame() : nullptr;
		pipeline_.process(ctx, clock_);
		for (int i = 0; i < observerCount_; ++i)
			observers_[i]->onFrame(ctx, clock_.nowNs());
		if (!delaying) {
			send(lease);
			continue;
		}
		if (held)
			send(held);
		held = std::move(lease);
	}
	// The last frame a delaying stage held back goes out as it was captured: nothing is lost.
	if (held)
		send(held);
	outQueue.close();
	capture.join();
	sink.join();
	inQueue_ = outQueue_ = nullptr;
	if (failed_.load())
		return ioError(failure_.c_str());
	return Status::ok();
}

double FrameLoop::fps() const noexcept
{
	const std::int64_t frames = counters_.framesOut.load();
	const std::int64_t span = counters_.lastOutputNs.load() - counters_.firstCaptureNs.load();
	if (frames < 2 || span <= 0)
		return 0.0;
	// All frames over the time from the first capture to the last output.
	return static_cast<double>(frames) * 1e9 / static_cast<double>(span);
}

} // namespace moodcam
