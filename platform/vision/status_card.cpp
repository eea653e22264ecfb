// A calm dark card with a crossed-out camera and one line of text, scaled to the frame.
#include "platform/vision/status_card.hpp"

#include <opencv2/imgproc.hpp>

namespace moodcam {

void drawCameraUnavailable(const ImageView &bgr)
{
	if (bgr.empty() || bgr.format != PixelFormat::Bgr888)
		return;
	cv::Mat m(bgr.height, bgr.width, CV_8UC3, bgr.planes[0], bgr.strides[0]);
	m.setTo(cv::Scalar(48, 40, 36));
	const double u = bgr.height / 720.0; // layout unit: 1 at 720p
	const cv::Point c(bgr.width / 2, bgr.height / 2 - static_cast<int>(60 * u));
	const cv::Scalar ink(200, 200, 200);
	const int t = std::max(1, static_cast<int>(6 * u));
	// Camera body, lens, and a slash across.
	cv::rectangle(m,
		      cv::Rect(c.x - static_cast<int>(90 * u), c.y - static_cast<int>(55 * u), static_cast<int>(150 * u),
			       static_cast<int>(110 * u)),
		      ink, t, cv::LINE_AA);
	cv::circle(m, cv::Point(c.x - static_cast<int>(15 * u), c.y), static_cast<int>(32 * u), ink, t, cv::LINE_AA);
	const cv::Point tri[3] = { { c.x + static_cast<int>(60 * u), c.y - static_cast<int>(25 * u) },
				   { c.x + static_cast<int>(100 * u), c.y - static_cast<int>(50 * u) },
				   { c.x + static_cast<int>(100 * u), c.y + static_cast<int>(50 * u) } };
	cv::polylines(m, std::vector<cv::Point>(tri, tri + 3), true, ink, t, cv::LINE_AA);
	cv::line(m, { c.x - static_cast<int>(120 * u), c.y + static_cast<int>(85 * u) },
		 { c.x + static_cast<int>(120 * u), c.y - static_cast<int>(85 * u) }, cv::Scalar(80, 80, 230), t + 2, cv::LINE_AA);
	const std::string text = "camera unavailable - reconnecting";
	const double scale = 1.1 * u;
	int base = 0;
	const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, std::max(1, static_cast<int>(2 * u)), &base);
	cv::putText(m, text, { (bgr.width - size.width) / 2, c.y + static_cast<int>(160 * u) }, cv::FONT_HERSHEY_SIMPLEX, scale, ink,
		    std::max(1, static_cast<int>(2 * u)), cv::LINE_AA);
}

} // namespace moodcam
