// What both face-api converters share: the weights manifest read into float tensors, and the
// per-channel int8 rounding of weight matrices (terms in core/nn/kernels/kernels.hpp).
#pragma once

#include "core/base/status.hpp"
#include "core/nn/model_file.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace moodcam::convert {

// @vladmandic/face-api's weights manifest and .bin → float tensors under face-api's names
// (uint8-quantised tensors dequantised, value = q·scale + min; float32 ones as they are). A missing,
// malformed, short or overlong file is an error naming it.
Result<nn::ModelFile> importFaceApi(const std::string &manifestPath, const std::string &weightsPath);

struct Quantised {
	std::vector<std::int8_t> q;
	std::vector<float> scales;
};

// rows × cols matrix `w` (row r = one output channel) → symmetric int8 per row.
Quantised quantiseRows(const std::vector<float> &w, int rows, int cols);

// [inner][cout] → [cout][inner] (e.g. HWIO [kh][kw][ci][co] → [co][kh·kw·ci]).
std::vector<float> transposeToRows(const std::vector<float> &w, int inner, int cout);

} // namespace moodcam::convert
