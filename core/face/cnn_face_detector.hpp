// Face detection with face-api's TinyFaceDetector on the box's own int8 engine (DESIGN.md §1).
#pragma once

#include "core/base/status.hpp"
#include "core/face/face_detector.hpp"
#include "core/nn/face_detector_net.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace moodcam {

struct CnnFaceDetectorSettings {
	// S: the search region, padded at the bottom/right to a square, is resized to S×S (a multiple of
	// 32 in 64..1024). The net then runs on the top/left part of that square that holds the region,
	// rounded up to whole 32-pixel cells. Larger S finds smaller faces and costs ≈ S².
	int inputSize = 416;
	// Below face-api's 0.5, which misses turned faces (its own detector misses them too, at 0.34 to
	// 0.40 on the real test photos). What the lower one adds where there is no face (colour bars at
	// 0.32) the tracker turns down by the landmarks' plausibility.
	float scoreThreshold = 0.3f;
	float iouThreshold = 0.4f; // non-maximum suppression, face-api's value
	// Run the float reference network instead of the int8 one (checks and tools; it allocates
	// on its first run).
	bool float32 = false;
	// The int8 path; null picks the fastest this CPU runs.
	const nn::KernelSet *kernels = nullptr;
};

// A search region in whole frame pixels, inside the frame.
struct PixelRect {
	int x = 0, y = 0, w = 0, h = 0;
};

// The frame part a detect() call searches: roi (rounded outwards) clipped to the frame, or the
// whole frame; nullopt when that is empty.
std::optional<PixelRect> searchRegion(const ImageView &frame, const FaceBox *roi) noexcept;

// Net input height and width for a region at input size S (see CnnFaceDetectorSettings).
void detectorInputShape(const PixelRect &region, int inputSize, int &netH, int &netW) noexcept;

// Samples the region of frame as face-api does (pad bottom/right with zeros to a square, resize
// bilinear with TF's legacy coordinates src = dst · side / S) into normalised RGB [netH][netW][3].
void sampleDetectorInput(const ImageView &frame, const PixelRect &region, int inputSize, int netH, int netW, float *out) noexcept;

class CnnFaceDetector final : public FaceDetector
{
public:
	// Reads and checks the model file (moodcam-convert-face-detector's detector.mcm) and sizes
	// every buffer for the settings; detect() then allocates nothing (int8 network).
	static Result<std::unique_ptr<CnnFaceDetector>> open(const std::string &modelPath, const CnnFaceDetectorSettings &settings = {});

	// Boxes in frame pixels (clipped to the frame), largest first.
	int detect(const ImageView &frame, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept override;
	// Scores are face-api's: sigmoid of the box's objectness.
	int detectScored(const ImageView &frame, const FaceBox *roi, FaceBox *faces, float *scores, int maxFaces) noexcept override;

	const CnnFaceDetectorSettings &settings() const noexcept { return settings_; }
	const char *kernelName() const noexcept { return s8_ ? s8_->kernels().name : "float32"; }

private:
	struct Candidate {
		FaceBox box;
		float score;
	};
	void sampleS8(const ImageView &frame, const PixelRect &region, int netH, int netW) noexcept;

	CnnFaceDetectorSettings settings_;
	nn::DetectorAnchors anchors_ {};
	std::unique_ptr<nn::FaceDetectorNetS8> s8_;
	std::unique_ptr<nn::FaceDetectorNetF32> f32_;
	std::vector<float> inputF32_;
	std::vector<float> output_;
	std::vector<Candidate> candidates_;
	std::vector<int> columns_; // per net column: source x0, x1
	std::vector<float> columnFrac_;
};

} // namespace moodcam
