// Line charts as PNG (loss curves, blendshape weights over time), drawn with OpenCV.
#pragma once

#include "core/base/status.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace moodcam::train {

struct PlotSeries {
	std::string name;
	std::vector<float> y; // one value per x
	cv::Scalar colour; // BGR
};

struct PlotSettings {
	std::string title;
	std::string xLabel;
	std::string yLabel;
	int width = 900;
	int height = 420;
	bool logY = false; // for losses spanning decades
};

// x [n] shared by every series; each series holds n values (non-finite ones are skipped).
cv::Mat linePlot(const std::vector<float> &x, const std::vector<PlotSeries> &series, const PlotSettings &settings);
// Several plots stacked vertically into one image.
cv::Mat stackPlots(const std::vector<cv::Mat> &plots);
Status writePng(const std::string &path, const cv::Mat &image);

} // namespace moodcam::train
