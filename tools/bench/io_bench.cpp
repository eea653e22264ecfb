// io/ and pipeline/: the firmware's frame loop end to end. io/ reads a real video file through
// OpenCV/FFmpeg into a null sink (passthrough FPS); pipeline/ runs the loop on the fake camera,
// which isolates the loop's own cost from decoding.
#include "core/base/owned_image.hpp"
#include "firmware/frame_loop.hpp"
#include "platform/api/clock.hpp"
#include "platform/fake/fake_camera.hpp"
#include "platform/fake/recording_sink.hpp"
#include "platform/file/file_sinks.hpp"
#include "platform/file/file_sources.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <unistd.h>

using namespace moodcam;

namespace {

constexpr int kClipFrames = 90;

// A file-like (non-live) test-pattern camera of kClipFrames frames.
FakeCameraScript clipScript(int w, int h)
{
	FakeCameraScript script;
	script.width = w;
	script.height = h;
	script.live = false;
	script.frames = kClipFrames;
	return script;
}

// A test-pattern clip of the given size, written once per process.
std::string clipPath(int w, int h)
{
	static std::map<std::pair<int, int>, std::string> made;
	auto it = made.find({ w, h });
	if (it != made.end())
		return it->second;
	const std::string path = std::filesystem::temp_directory_path() /
				 ("moodcam-bench-" + std::to_string(getpid()) + "-" + std::to_string(w) + "x" + std::to_string(h) + ".mp4");
	FakeCamera camera(clipScript(w, h), nullptr);
	auto sink = makeVideoFileSink(path, "mp4v");
	if (!camera.open().isOk() || !sink->open({ w, h, 30 }).isOk())
		return {};
	OwnedImage frame(PixelFormat::Bgr888, w, h);
	while (camera.read(frame.view()) == ReadResult::Frame)
		sink->write(frame.view());
	(void)sink->close();
	std::atexit([] {
		for (auto &[size, p] : made)
			std::filesystem::remove(p);
	});
	return made[{ w, h }] = path;
}

void runLoop(benchmark::State &state, CameraSource &source, std::int64_t &frames)
{
	SteadyClock clock;
	NullSink sink;
	Pipeline pipeline;
	FrameLoop loop(source, pipeline, sink, clock);
	if (!loop.configure({}).isOk() || !loop.run().isOk()) {
		state.SkipWithError("frame loop failed");
		return;
	}
	frames += loop.counters().framesOut.load();
}

void passthroughFile(benchmark::State &state)
{
	const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
	const std::string path = clipPath(w, h);
	if (path.empty()) {
		state.SkipWithError("cannot write the benchmark clip");
		return;
	}
	std::int64_t frames = 0;
	for (auto _ : state) {
		auto source = makeVideoFileSource(path, {});
		if (!source->open().isOk()) {
			state.SkipWithError("cannot open the benchmark clip");
			return;
		}
		runLoop(state, *source, frames);
	}
	state.counters["fps"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

void passthroughFake(benchmark::State &state)
{
	const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
	std::int64_t frames = 0;
	for (auto _ : state) {
		FakeCamera camera(clipScript(w, h), nullptr);
		if (!camera.open().isOk()) {
			state.SkipWithError("fake camera");
			return;
		}
		runLoop(state, camera, frames);
	}
	state.counters["fps"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

} // namespace

BENCHMARK(passthroughFile)
	->Name("io/passthrough_file_to_null")
	->Args({ 640, 480 })
	->Args({ 1280, 720 })
	->Unit(benchmark::kMillisecond)
	->UseRealTime();
BENCHMARK(passthroughFake)
	->Name("pipeline/passthrough_fake_to_null")
	->Args({ 640, 480 })
	->Args({ 1280, 720 })
	->Unit(benchmark::kMillisecond)
	->UseRealTime();
