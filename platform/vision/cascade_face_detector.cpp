// LBP cascade detection: grey, downscale, detectMultiScale, boxes back in frame pixels.
#include "platform/vision/cascade_face_detector.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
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

namespace {

constexpr std::uintmax_t kMaxCascadeBytes = 4u << 20; // OpenCV's own cascades are 50 KB to 1 MB
constexpr int kMaxCascadeDepth = 32; // theirs nest 7 deep

// How deep the XML elements nest, at the deepest; OpenCV's parsers recurse once per level, and
// 20,000 levels overflow the stack before they can say no.
int xmlDepth(const std::string &text)
{
	int depth = 0, deepest = 0;
	for (std::size_t i = text.find('<'); i != std::string::npos; i = text.find('<', i + 1)) {
		const auto skipTo = [&](const char *end) {
			const std::size_t e = text.find(end, i);
			return e == std::string::npos ? text.size() : e;
		};
		if (text.compare(i, 4, "<!--") == 0)
			i = skipTo("-->");
		else if (text.compare(i, 9, "<![CDATA[") == 0)
			i = skipTo("]]>");
		else if (text.compare(i, 2, "<?") == 0 || text.compare(i, 2, "<!") == 0)
			i = skipTo(">");
		else if (text.compare(i, 2, "</") == 0)
			--depth;
		else {
			const std::size_t close = skipTo(">");
			if (close < text.size() && close > i && text[close - 1] != '/')
				deepest = std::max(deepest, ++depth);
			i = close;
		}
		if (i >= text.size())
			break;
	}
	return deepest;
}

} // namespace

Result<std::unique_ptr<CascadeFaceDetector>> CascadeFaceDetector::open(const std::string &path, const CascadeSettings &settings)
{
	// Checked before OpenCV parses it, and then parsed from the bytes checked.
	std::error_code ec;
	if (!std::filesystem::is_regular_file(path, ec))
		return notFound("face detector '" + path + "': no such file");
	const std::uintmax_t size = std::filesystem::file_size(path, ec);
	if (ec || size > kMaxCascadeBytes)
		return invalidArgument("face detector '" + path + "': " + std::to_string(size) + " bytes, larger than the " +
				       std::to_string(kMaxCascadeBytes >> 20) + " MiB a cascade may have");
	std::string text;
	{
		std::ifstream in(path, std::ios::binary);
		std::ostringstream s;
		s << in.rdbuf();
		text = s.str();
		if (!in && !in.eof())
			return ioError("face detector '" + path + "': cannot read");
	}
	std::size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
	while (start < text.size() && std::isspace(static_cast<unsigned char>(text[start])))
		++start;
	if (text.compare(start, 5, "<?xml") != 0)
		return invalidArgument("face detector '" + path + "': not an XML cascade file (YAML and JSON are not taken)");
	if (const int depth = xmlDepth(text); depth > kMaxCascadeDepth)
		return invalidArgument("face detector '" + path + "': XML nested " + std::to_string(depth) +
				       " levels deep, more than a cascade has (" + std::to_string(kMaxCascadeDepth) + ")");
	std::unique_ptr<CascadeFaceDetector> d(new CascadeFaceDetector());
	bool loaded = false;
	try {
		cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
		loaded = fs.isOpened() && d->impl_->cascade.read(fs.getFirstTopLevelNode());
	} catch (const cv::Exception &e) {
		return invalidArgument("face detector '" + path + "': not an OpenCV cascade file (" + e.err + ")");
	}
	if (!loaded || d->impl_->cascade.empty())
		return invalidArgument("face detector '" + path + "': not an OpenCV cascade file");
	// A HAAR (or HOG) cascade finds faces too, thirty times slower than the frame allows.
	constexpr int kLbp = 1; // OpenCV's FeatureEvaluator::LBP (HAAR 0, HOG 2), not in its public headers
	if (d->impl_->cascade.getFeatureType() != kLbp)
		return invalidArgument("face detector '" + path +
				       "': not an LBP cascade (HAAR and HOG run about 30x slower); use an "
				       "LBP cascade or the CNN detector (detector.mcm)");
	if (!(settings.minFaceFraction > 0.0f && settings.minFaceFraction <= 1.0f) || settings.scaleFactor <= 1.0 ||
	    settings.minNeighbors < 0)
		return invalidArgument("face detector settings are out of range");
	d->impl_->settings = settings;
	return d;
}

namespace {

// The searched area as a small grey image. Colour frames are shrunk before the grey conversion
// (fewer pixels to convert); NV12 already has its grey plane.
bool smallGrey(const ImageView &f, const cv::Rect &area, double scale, cv::Mat &grey, cv::Mat &small)
{
	const cv::Size size(std::max(1, static_cast<int>(area.width * scale)), std::max(1, static_cast<int>(area.height * scale)));
	auto shrink = [&](const cv::Mat &from, cv::Mat &to) {
		if (scale < 1.0)
			cv::resize(from, to, size, 0, 0, cv::INTER_LINEAR);
		else
			from.copyTo(to);
	};
	switch (f.format) {
	case PixelFormat::Bgr888:
	case PixelFormat::Rgb888:
		shrink(cv::Mat(f.height, f.width, CV_8UC3, f.planes[0], f.strides[0])(area), grey);
		cv::cvtColor(grey, small, f.format == PixelFormat::Bgr888 ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY);
		return true;
	case PixelFormat::Yuyv:
		cv::cvtColor(cv::Mat(f.height, f.width, CV_8UC2, f.planes[0], f.strides[0]), grey, cv::COLOR_YUV2GRAY_YUY2);
		shrink(grey(area), small);
		return true;
	case PixelFormat::Nv12:
		shrink(cv::Mat(f.height, f.width, CV_8UC1, f.planes[0], f.strides[0])(area), small);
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
		cv::Rect area(0, 0, frame.width, frame.height);
		if (roi) {
			const cv::Rect want(static_cast<int>(roi->x), static_cast<int>(roi->y), static_cast<int>(roi->w),
					    static_cast<int>(roi->h));
			area &= want;
		}
		if (area.width < 16 || area.height < 16)
			return 0;
		// The smallest face searched maps to the cascade window.
		const cv::Size window = m.cascade.getOriginalWindowSize();
		const float fraction = roi ? m.settings.roiMinFaceFraction : m.settings.minFaceFraction;
		const double scale = std::min(1.0, window.height / (static_cast<double>(fraction) * area.height));
		if (!smallGrey(frame, area, scale, m.grey, m.small))
			return 0;
		m.found.clear();
		m.cascade.detectMultiScale(m.small, m.found, m.settings.scaleFactor, m.settings.minNeighbors, 0, window);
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
