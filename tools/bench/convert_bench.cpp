// convert/: pixel-format conversion throughput at the box's frame sizes.
#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"
#include "platform/fake/fake_camera.hpp"

#include <benchmark/benchmark.h>

#include <vector>

using namespace moodcam;

namespace {

void convert(benchmark::State &state, PixelFormat from, PixelFormat to)
{
	const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
	OwnedImage bgr(PixelFormat::Bgr888, w, h), src(from, w, h), dst(to, w, h);
	FakeCamera::drawPattern(bgr.view(), 7);
	if (!convertImage(bgr.view(), src.view())) {
		state.SkipWithError("cannot make the source frame");
		return;
	}
	for (auto _ : state) {
		convertImage(src.view(), dst.view());
		benchmark::DoNotOptimize(dst.data());
		benchmark::ClobberMemory();
	}
	state.SetItemsProcessed(state.iterations());
	state.counters["Mpix/s"] =
		benchmark::Counter(static_cast<double>(w) * h * static_cast<double>(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
}

void sizes(benchmark::internal::Benchmark *b) { b->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMicrosecond); }

} // namespace

BENCHMARK_CAPTURE(convert, nv12_to_bgr, PixelFormat::Nv12, PixelFormat::Bgr888)->Name("convert/nv12_to_bgr")->Apply(sizes);
BENCHMARK_CAPTURE(convert, yuyv_to_bgr, PixelFormat::Yuyv, PixelFormat::Bgr888)->Name("convert/yuyv_to_bgr")->Apply(sizes);
BENCHMARK_CAPTURE(convert, bgr_to_nv12, PixelFormat::Bgr888, PixelFormat::Nv12)->Name("convert/bgr_to_nv12")->Apply(sizes);
BENCHMARK_CAPTURE(convert, bgr_to_yuyv, PixelFormat::Bgr888, PixelFormat::Yuyv)->Name("convert/bgr_to_yuyv")->Apply(sizes);
BENCHMARK_CAPTURE(convert, bgr_to_rgb, PixelFormat::Bgr888, PixelFormat::Rgb888)->Name("convert/bgr_to_rgb")->Apply(sizes);
