// Step 4 of compositor.hpp (the Laplacian pyramid blend of the difference layer) with OpenCV.
#pragma once

#include <opencv2/core.hpp>

#include <array>

namespace moodcam::composite {

// Step 4 of compositor.hpp on one region: layers is CV_32FC4 (D as B, G, R and the mask M, as
// CpuLayers writes them), result R_0 is CV_32FC3 of the same size, sides multiples of
// 2^(levels − 1). The scratch holds every pyramid level at its largest; configure() it once for
// the largest region, then blends of any smaller region allocate nothing.
class LaplacianBlender
{
public:
	void configure(int maxWidth, int maxHeight, int levels);
	int levels() const noexcept { return levels_; }
	// result: CV_32FC3, layers' size (a view into preallocated memory is kept as it is).
	void blend(const cv::Mat &layers, cv::Mat &result);

private:
	int levels_ = 0;
	std::array<cv::Mat, 8> gauss_; // G_l, CV_32FC4, at the largest size of level l
	std::array<cv::Mat, 8> blended_; // R_l, CV_32FC3
	cv::Mat up4_, up3_;
};

} // namespace moodcam::composite
