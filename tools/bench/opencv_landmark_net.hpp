// The landmark network rebuilt layer by layer in OpenCV DNN from the same float weights: the
// speed baseline in moodcam-bench and an independent check of our float implementation.
#pragma once

#include "core/base/status.hpp"
#include "core/nn/model_file.hpp"

#include <opencv2/dnn.hpp>

namespace moodcam {

Result<cv::dnn::Net> buildOpenCvLandmarkNet(const nn::ModelFile &model);

// input: normalised RGB [112][112][3] (as LandmarkNetF32 takes it). Writes 136 values.
void runOpenCvLandmarkNet(cv::dnn::Net &net, const float *input, float *out);

} // namespace moodcam
