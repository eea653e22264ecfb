// The frame loop: capture thread -> pipeline (calling thread) -> sink thread, over a fixed pool.
#pragma once

#include "core/base/clock.hpp"
#include "core/base/frame_pool.hpp"
#include "core/pipeline/duration_series.hpp"
#include "core/pipeline/pipeline.hpp"
#include "firmware/frame_queue.hpp"
#include "platform/api/camera_source.hpp"
#include "platform/api/video_sink.hpp"

#include <atomic>
#include <cstdint>
#include <string>

namespace moodcam {

struct FrameLoopSettings {
	int queueDepth = 2; // frames waiting between two threads, each side
	std::int64_t maxFrames = 0; // stop after this many captured frames (0: until the source ends)
	PixelFormat format = PixelFormat::Bgr888;
	// Live sources drop the oldest waiting frame when a stage falls behind, so latency stays
	// bounded. Non-live sources (files) wait instead, and nothing is lost.
	bool dropWhenBehind = false;
	// A live run ends with the source's (sink's) error after this many failed reads (writes) in a
	// row; single failures are counted and skipped. A non-live run ends at the first failure.
	int maxConsecutiveSourceErrors = 100;
	int maxConsecutiveSinkErrors = 100;
	// Called on the sink thread when a write fails after one that did not (or first), with the
	// sink's error, and with null when writes go through again: frames a live output drops are said,
	// once per spell, instead of only counted. Must not block.
	void (*sinkTrouble)(void *context, const char *error) noexcept = nullptr;
	void *sinkTroubleContext = nullptr;
	// Frames twice as wide: the input as captured on the left, the output on the right.
	bool sideBySide = false;
};

// Counters written by the loop's threads; read them after run() (or as relaxed snapshots).
struct LoopCounters {
	std::atomic<std::int64_t> framesIn { 0 }; // delivered by the source
	std::atomic<std::int64_t> framesOut { 0 }; // accepted by the sink
	std::atomic<std::int64_t> dropped { 0 }; // captured but never written
	std::atomic<std::int64_t> sourceErrors { 0 };
	std::atomic<std::int64_t> sourceTimeouts { 0 };
	std::atomic<std::int64_t> sinkErrors { 0 };
	std::atomic<std::int64_t> maxAgeFrames { 0 }; // newest captured sequence minus the written one, worst case
	std::atomic<std::int64_t> firstCaptureNs { 0 };
	std::atomic<std::int64_t> lastOutputNs { 0 };
};

// Sees every frame right after the stage list, on the pipeline thread (the service watchdog and
// health records). Must be allocation-free and quick.
class FrameObserver
{
public:
	virtual ~FrameObserver() = default;
	virtual void onFrame(const FrameContext &ctx, std::int64_t nowNs) noexcept = 0;
};

class FrameLoop
{
public:
	FrameLoop(CameraSource &source, Pipeline &pipeline, VideoSink &sink, Clock &clock);

	// Sizes the frame pool for the source's frames. The source must be open.
	Status configure(const FrameLoopSettings &settings);

	// Optional, up to kMaxObservers, called in the order added; add before run().
	static constexpr int kMaxObservers = 2;
	bool addObserver(FrameObserver *observer) noexcept
	{
		if (!observer || observerCount_ >= kMaxObservers)
			return false;
		observers_[observerCount_++] = observer;
		return true;
	}

	// Runs until the source ends, maxFrames, requestStop() or a fatal error. Returns that error
	// (a read or write error, see FrameLoopSettings), or ok. Once per FrameLoop.
	Status run();

	// Thread-safe and async-signal-safe (one lock-free atomic store).
	void requestStop() noexcept { stop_.store(true, std::memory_order_relaxed); }
	bool stopRequested() const noexcept { return stop_.load(std::memory_order_relaxed); }

	const LoopCounters &counters() const noexcept { return counters_; }
	const DurationSeries &captureTimes() const noexcept { return captureTimes_; }
	const DurationSeries &outputTimes() const noexcept { return outputTimes_; }
	const DurationSeries &latencies() const noexcept { return latencies_; }
	const Pipeline &pipeline() const noexcept { return pipeline_; }
	// Frames per second between the first capture and the last output.
	double fps() const noexcept;

private:
	void captureThread() noexcept;
	void sinkThread() noexcept;
	void fail(const char *message) noexcept;

	CameraSource &source_;
	Pipeline &pipeline_;
	VideoSink &sink_;
	Clock &clock_;
	FrameLoopSettings settings_;
	FramePool pool_;
	FrameQueue *inQueue_ = nullptr;
	FrameQueue *outQueue_ = nullptr;
	std::atomic<bool> stop_ { false };
	std::atomic<bool> failed_ { false };
	bool ran_ = false;
	FrameObserver *observers_[kMaxObservers] = {};
	int observerCount_ = 0;
	std::atomic<std::int64_t> newestSequence_ { -1 };
	ErrorText failure_;
	LoopCounters counters_;
	DurationSeries captureTimes_, outputTimes_, latencies_;
};

} // namespace moodcam
