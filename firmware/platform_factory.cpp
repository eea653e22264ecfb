// Source and sink selection by the shape of the config string.
#include "firmware/platform_factory.hpp"

#include "firmware/fitted_source.hpp"
#include "firmware/paced_source.hpp"
#include "firmware/resilient_source.hpp"
#include "platform/fake/fake_camera.hpp"
#include "platform/fake/recording_sink.hpp"
#include "platform/file/file_names.hpp"
#include "platform/file/file_sinks.hpp"
#include "platform/file/file_sources.hpp"
#include "platform/system/health_text.hpp"
#include "platform/v4l2/v4l2_camera_source.hpp"
#include "platform/v4l2/v4l2_output_sink.hpp"
#include "platform/vision/cpu_compositor.hpp"
#if MOODCAM_HAVE_GLES
#include "platform/gles/gles_compositor.hpp"
#endif
#include "platform/vision/status_card.hpp"
#if MOODCAM_HAVE_LIBCAMERA
#include "platform/libcamera/libcamera_source.hpp"
#endif
#if MOODCAM_HAVE_DRM
#include "platform/drm/drm_sink.hpp"
#endif
#if MOODCAM_HAVE_SYSTEMD
#include "platform/systemd/journal_health_log.hpp"
#include "platform/systemd/sd_notifier.hpp"
#endif

#include <filesystem>

namespace moodcam {

namespace fs = std::filesystem;

namespace {

bool startsWith(const std::string &s, const char *prefix) { return s.rfind(prefix, 0) == 0; }

} // namespace

Result<std::unique_ptr<CameraSource>> makeSource(const InputConfig &input, Clock &clock, CameraWatch watch)
{
	const std::string &src = input.source;
	if (startsWith(src, "camera:") || startsWith(src, "v4l2:")) {
		ResilientSettings rs;
		rs.width = input.width > 0 ? input.width : 1280;
		rs.height = input.height > 0 ? input.height : 720;
		rs.fps = input.fps;
		SourceMaker maker;
		if (startsWith(src, "camera:")) {
#if MOODCAM_HAVE_LIBCAMERA
			const LibcameraSettings ls { src.substr(7), rs.width, rs.height, rs.fps, 4, 200 };
			const FrameFit fit = input.fit;
			maker = [ls, fit] {
				return std::unique_ptr<CameraSource>(
					std::make_unique<FittedSource>(std::make_unique<LibcameraSource>(ls), ls.width, ls.height, fit));
			};
#else
			return unavailable("input '" + src + "': this build has no libcamera (MOODCAM_WITH_LIBCAMERA)");
#endif
		} else {
			const std::string device = src.substr(5);
			const int w = rs.width, h = rs.height;
			const double fps = rs.fps;
			const FrameFit fit = input.fit;
			maker = [device, w, h, fps, fit] {
				return std::unique_ptr<CameraSource>(
					std::make_unique<FittedSource>(std::make_unique<V4l2CameraSource>(device, w, h, fps), w, h, fit));
			};
		}
		return std::unique_ptr<CameraSource>(
			std::make_unique<ResilientSource>(std::move(maker), rs, clock, drawCameraUnavailable, watch.log, watch.lost));
	}

	std::unique_ptr<CameraSource> source;
	if (src == "test-pattern") {
		FakeCameraScript script;
		script.width = input.width > 0 ? input.width : 1280;
		script.height = input.height > 0 ? input.height : 720;
		script.fps = input.fps;
		script.live = input.realtime;
		script.frames = input.frames > 0 ? input.frames : -1;
		return std::unique_ptr<CameraSource>(std::make_unique<FakeCamera>(script, &clock));
	}

	FileSourceOptions options;
	options.width = input.width;
	options.height = input.height;
	options.frames = input.frames;
	options.fps = input.fps;
	options.fit = input.fit;
	std::error_code ec;
	if (fs::is_directory(src, ec))
		source = makeImageFolderSource(src, options);
	else if (isImagePath(src))
		source = makeStillImageSource(src, options);
	else
		source = makeVideoFileSource(src, options);
	if (input.realtime)
		source = std::make_unique<PacedSource>(std::move(source), input.fps, clock);
	return source;
}

Result<std::unique_ptr<VideoSink>> makeSink(const OutputConfig &output)
{
	const std::string &sink = output.sink;
	if (startsWith(sink, "v4l2:"))
		return std::unique_ptr<VideoSink>(std::make_unique<V4l2OutputSink>(sink.substr(5), output.v4l2Format));
	if (sink == "hdmi" || startsWith(sink, "hdmi:") || sink == "hdmi-gl" || startsWith(sink, "hdmi-gl:")) {
#if MOODCAM_HAVE_DRM
		const bool gl = startsWith(sink, "hdmi-gl");
		const std::size_t card = gl ? 8 : 5;
		return std::unique_ptr<VideoSink>(std::make_unique<DrmSink>(sink.size() > card ? sink.substr(card) : std::string(),
									    systemDrmApi(), gl ? DrmScanout::Gl : DrmScanout::Dumb));
#else
		return unavailable("output '" + sink + "': this build has no DRM/KMS (MOODCAM_WITH_DRM)");
#endif
	}
	if (sink == "null")
		return std::unique_ptr<VideoSink>(std::make_unique<NullSink>());
	std::error_code ec;
	if (sink.back() == '/' || fs::is_directory(sink, ec))
		return makePngSequenceSink(sink.back() == '/' ? sink : sink + "/");
	if (sink.find('%') != std::string::npos && lowerExtension(sink) == ".png")
		return makePngSequenceSink(sink);
	if (isVideoPath(sink))
		return makeVideoFileSink(sink, output.codec);
	return invalidArgument("output '" + sink +
			       "': unknown kind of output; use null, a video file (.mp4, .avi, .mkv, .mov), a folder/ or frames/%06d.png");
}

Result<std::unique_ptr<composite::Compositor>> makeCompositor(CompositorKind kind, std::string *note)
{
	if (kind == CompositorKind::Cpu)
		return composite::makeCpuCompositor();
#if MOODCAM_HAVE_GLES
	auto context = EglContext::open(EglPlatform::Auto);
	if (context)
		return std::unique_ptr<composite::Compositor>(std::make_unique<composite::GlesCompositor>(std::move(*context)));
	if (kind == CompositorKind::Gles)
		return context.status().withContext("compositor 'gles'");
	if (note)
		*note = context.status().message();
#else
	if (kind == CompositorKind::Gles)
		return unavailable("compositor 'gles': this build has no EGL/GLES (MOODCAM_WITH_GLES)");
	if (note)
		*note = "this build has no EGL/GLES";
#endif
	return composite::makeCpuCompositor();
}

std::unique_ptr<ServiceNotifier> makeNotifier()
{
#if MOODCAM_HAVE_SYSTEMD
	if (auto n = makeSdNotifier())
		return n;
#endif
	return std::make_unique<NullNotifier>();
}

std::unique_ptr<HealthLog> makeHealthLog()
{
#if MOODCAM_HAVE_SYSTEMD
	if (auto j = makeJournalHealthLog())
		return j;
#endif
	return makeStderrHealthLog();
}

} // namespace moodcam
