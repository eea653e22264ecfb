// LBP cascade detection: grey, downscale, detectMultiScale, boxes back in frame pixels.
#include "platform/vision/cascade_face_detector.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include <algorithm>
#include <filesystem>
#include <vector>

namespace moodcam {

struct CascadeFaceDetector::Impl {
	cv::CascadeClassifier cascade;
	CascadeSettings settings;
	cv::Mat grey;
	cv::Mat small;
	std::vector<cv::Rect> found;
};

CascadeFaceDetector::CascadeFaceDetector() : impl_(std::make_unique<Impl>()) {}
CascadeFaceDetector::~CascadeFaceDetector() = default;

Result<std::unique_ptr<CascadeFaceDetector>> CascadeFaceDetector::open(const std::string &path, const CascadeSettings &settings)
{
	std::error_code ec;
	if (!std::filesystem::is_regular_file(path, ec))
		return notFound("face detector '" + path + "': no such file");
	std::unique_ptr<CascadeFaceDetector> d(new CascadeFaceDetector());
	bool loaded = false;
	try {
		loaded = d->impl_->cascade.load(path);
	} catch (const cv::Exception &e) {
		return invalidArgument("face detector '" + path + "': " + e.what());
	}
	if (!loaded || d->impl_->cascade.empty())
		return invalidArgument("face detector '" + path + "': not an OpenCV cascade file");
	if (settings.maxWidth < 32 || settings.minFacePx < 8 || settings.scaleFactor <= 1.0 || settings.minNeighbors < 0)
		return invalidArgument("face detector settings are out of range");
	d->impl_->settings = settings;
	return d;
}

namespace {

bool toGrey(const ImageView &f, cv::Mat &grey)
{
	switch (f.format) {
	case PixelFormat::Bgr888:
		cv::cvtColor(cv::Mat(f.height, f.width, CV_8UC3, f.planes[0], f.strides[0]), grey, cv::COLOR_BGR2GRAY);
		return true;
	case PixelFormat::Rgb888:
		cv::cvtColor(cv::Mat(f.height, f.width, CV_8UC3, f.planes[0], f.strides[0]), grey, cv::COLOR_RGB2GRAY);
		return true;
	case PixelFormat::Yuyv:
		cv::cvtColor(cv::Mat(f.height, f.width, CV_8UC2, f.planes[0], f.strides[0]), grey, cv::COLOR_YUV2GRAY_YUY2);
		return true;
	case PixelFormat::Nv12:
		grey = cv::Mat(f.height, f.width, CV_8UC1, f.planes[0], f.strides[0]);
		return true;
	}
	return false;
}

} // namespace

int CascadeFaceDetector::detect(const ImageView &frame, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept
{
	if (frame.empty() || maxFaces <= 0)
		return 0;
	Impl &m = *impl_;
	try {
		if (!toGrey(frame, m.grey))
			return 0;
		cv::Rect area(0, 0, frame.width, frame.height);
		if (roi) {
			const cv::Rect want(static_cast<int>(roi->x), static_cast<int>(roi->y), static_cast<int>(roi->w),
					    static_cast<int>(roi->h));
			area &= want;
		}
		if (area.width < 16 || area.height < 16)
			return 0;
		const cv::Mat region = m.grey(area);
		const double scale = std::min(1.0, static_cast<double>(m.settings.maxWidth) / area.width);
		if (scale < 1.0)
			cv::resize(region, m.small, cv::Size(), scale, scale, cv::INTER_AREA);
		else
			region.copyTo(m.small);
		const int minPx = m.settings.minFacePx;
		m.found.clear();
		m.cascade.detectMultiScale(m.small, m.found, m.settings.scaleFactor, m.settings.minNeighbors, 0, cv::Size(minPx, minPx));
		std::sort(m.found.begin(), m.found.end(), [](const cv::Rect &a, const cv::Rect &b) { return a.area() > b.area(); });
		const int n = std::min<int>(maxFaces, static_cast<int>(m.found.size()));
		for (int i = 0; i < n; ++i) {
			const cv::Rect &r = m.found[i];
			faces[i] = { static_cast<float>(area.x + r.x / scale), static_cast<float>(area.y + r.y / scale),
				     static_cast<float>(r.width / scale), static_cast<float>(r.height / scale) };
		}
		return n;
	} catch (...) {
		return 0;
	}
}

} // namespace moodcam
