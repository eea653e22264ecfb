// The one place that chooses between real and fake back ends, from config.
#pragma once

#include "core/base/clock.hpp"
#include "core/composite/compositor.hpp"
#include "firmware/config.hpp"
#include "platform/api/camera_source.hpp"
#include "platform/api/health_log.hpp"
#include "platform/api/service_notifier.hpp"
#include "platform/api/video_sink.hpp"

#include <atomic>
#include <memory>

namespace moodcam {

// Where a live camera reports its losses and returns (both may be null).
struct CameraWatch {
	HealthLog *log = nullptr;
	std::atomic<bool> *lost = nullptr;
};

// The source the config names (not yet opened). Cameras ("camera:", "camera:N", "camera:ID" for
// libcamera, "v4l2:/dev/videoN" for a USB webcam) come wrapped so that a loss keeps frames coming.
Result<std::unique_ptr<CameraSource>> makeSource(const InputConfig &input, Clock &clock, CameraWatch watch = {});
// The sink the config names (not yet opened).
Result<std::unique_ptr<VideoSink>> makeSink(const OutputConfig &output);

// The compositor the config asks for. Auto: GLES when an EGL display (GBM on the box, surfaceless
// Mesa elsewhere) opens, otherwise the CPU reference; `note` then says why the GPU is not used.
Result<std::unique_ptr<composite::Compositor>> makeCompositor(CompositorKind kind, std::string *note = nullptr);

// sd_notify under systemd (NOTIFY_SOCKET set, built with libsystemd); otherwise one that does nothing.
std::unique_ptr<ServiceNotifier> makeNotifier();

// The journal when journald runs (and libsystemd is built in); otherwise stderr.
std::unique_ptr<HealthLog> makeHealthLog();

} // namespace moodcam
