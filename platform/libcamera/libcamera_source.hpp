// The Pi camera through libcamera (0.0.3 API, Debian 12): one NV12 stream, buffers and requests
// allocated once and requeued, frames converted into the frame loop's slots.
#pragma once

#include "platform/api/camera_source.hpp"

#include <memory>
#include <string>

namespace moodcam {

struct LibcameraSettings {
	std::string camera; // "" = the first camera, a number = its index, else a camera id
	int width = 1280;
	int height = 720;
	double fps = 30.0;
	int bufferCount = 4;
	int timeoutMs = 200; // a read that waits this long returns Timeout
};

class LibcameraSource final : public CameraSource
{
public:
	explicit LibcameraSource(const LibcameraSettings &settings);
	~LibcameraSource() override;

	// Starts the camera manager, picks and configures the camera; errors name it and the problem
	// ("libcamera: no camera found (0 cameras)", "camera 'imx708...': cannot give 1280x720 NV12").
	Status open() override;
	const SourceInfo &info() const noexcept override;
	ReadResult read(const ImageView &dst) noexcept override;
	std::int64_t lastTimestampNs() const noexcept override;
	const char *lastError() const noexcept override;
	void interrupt() noexcept override;

private:
	struct Impl;
	std::unique_ptr<Impl> impl_;
};

} // namespace moodcam
