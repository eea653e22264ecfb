// A small chart renderer: axes with round ticks, one polyline per series, a legend.
#include "tools/train/line_plot.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace moodcam::train {

namespace {

constexpr int kLeft = 70, kRight = 20, kTop = 56, kBottom = 46;

double niceStep(double span, int ticks)
{
	const double raw = span / std::max(ticks, 1);
	const double p = std::pow(10.0, std::floor(std::log10(raw)));
	for (double m : { 1.0, 2.0, 5.0, 10.0 })
		if (raw <= m * p)
			return m * p;
	return 10.0 * p;
}

std::string label(double v)
{
	char text[32];
	std::snprintf(text, sizeof text, "%g", std::fabs(v) < 1e-12 ? 0.0 : v);
	return text;
}

void text(cv::Mat &img, const std::string &s, cv::Point at, double scale = 0.45, cv::Scalar colour = { 40, 40, 40 })
{
	cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

} // namespace

cv::Mat linePlot(const std::vector<float> &x, const std::vector<PlotSeries> &series, const PlotSettings &settings)
{
	cv::Mat img(settings.height, settings.width, CV_8UC3, cv::Scalar(255, 255, 255));
	const auto value = [&](float v) { return settings.logY ? std::log10(std::max(v, 1e-6f)) : v; };
	double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
	for (float v : x)
		x0 = std::min<double>(x0, v), x1 = std::max<double>(x1, v);
	for (const PlotSeries &s : series)
		for (float v : s.y)
			if (std::isfinite(v))
				y0 = std::min<double>(y0, value(v)), y1 = std::max<double>(y1, value(v));
	if (!(x1 > x0))
		x1 = x0 + 1.0;
	if (!(y1 > y0))
		y0 -= 0.5, y1 += 0.5;
	const double pad = 0.05 * (y1 - y0);
	y0 -= pad, y1 += pad;
	const int w = settings.width - kLeft - kRight, h = settings.height - kTop - kBottom;
	const auto px = [&](double v) { return kLeft + static_cast<int>(std::lround((v - x0) / (x1 - x0) * w)); };
	const auto py = [&](double v) { return kTop + h - static_cast<int>(std::lround((v - y0) / (y1 - y0) * h)); };

	const double xs = niceStep(x1 - x0, 8), ys = niceStep(y1 - y0, 6);
	for (double t = std::ceil(x0 / xs) * xs; t <= x1 + 1e-9; t += xs) {
		cv::line(img, { px(t), kTop }, { px(t), kTop + h }, { 232, 232, 232 });
		text(img, label(t), { px(t) - 12, kTop + h + 18 });
	}
	for (double t = std::ceil(y0 / ys) * ys; t <= y1 + 1e-9; t += ys) {
		cv::line(img, { kLeft, py(t) }, { kLeft + w, py(t) }, { 232, 232, 232 });
		text(img, settings.logY ? "1e" + label(t) : label(t), { 6, py(t) + 5 });
	}
	cv::rectangle(img, { kLeft, kTop }, { kLeft + w, kTop + h }, { 90, 90, 90 });
	text(img, settings.title, { kLeft, 22 }, 0.55);
	text(img, settings.xLabel, { kLeft + w / 2 - 30, settings.height - 8 });
	text(img, settings.yLabel, { 6, kTop - 8 });

	for (const PlotSeries &s : series) {
		std::vector<cv::Point> run;
		const auto flush = [&] {
			if (run.size() > 1)
				cv::polylines(img, run, false, s.colour, 2, cv::LINE_AA);
			run.clear();
		};
		for (std::size_t i = 0; i < std::min(x.size(), s.y.size()); ++i) {
			if (!std::isfinite(s.y[i])) {
				flush();
				continue;
			}
			run.push_back({ px(x[i]), py(value(s.y[i])) });
		}
		flush();
	}
	// The legend in a row between the title and the plot, where no line can cross it.
	int lx = kLeft;
	for (const PlotSeries &s : series) {
		cv::line(img, { lx, kTop - 12 }, { lx + 24, kTop - 12 }, s.colour, 2, cv::LINE_AA);
		text(img, s.name, { lx + 30, kTop - 8 });
		lx += 42 + 9 * static_cast<int>(s.name.size());
	}
	return img;
}

cv::Mat stackPlots(const std::vector<cv::Mat> &plots)
{
	cv::Mat all;
	cv::vconcat(plots, all);
	return all;
}

Status writePng(const std::string &path, const cv::Mat &image)
{
	try {
		if (!cv::imwrite(path, image))
			return ioError("cannot write '" + path + "'");
	} catch (const cv::Exception &e) {
		return ioError("cannot write '" + path + "': " + e.what());
	}
	return Status::ok();
}

} // namespace moodcam::train
