// TinyFaceDetector: face-api's input sampling, the int8 (or float) net, its box decoding and NMS.
#include "core/face/cnn_face_detector.hpp"

#include "core/base/color_convert.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam {

namespace {

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

int roundUpToCells(int n) { return (n + nn::kDetectorCellPixels - 1) / nn::kDetectorCellPixels * nn::kDetectorCellPixels; }

// Source index pairs and fractions of TF's legacy bilinear resize, src = dst · side / S: index -1
// marks the zero padding right of / below the region.
// Taps of dst positions first..first+count-1.
void resizeTaps(int count, int regionSize, int side, int inputSize, int *taps, float *frac, int first = 0) noexcept
{
	const float scale = static_cast<float>(side) / static_cast<float>(inputSize);
	for (int i = 0; i < count; ++i) {
		const float s = static_cast<float>(first + i) * scale;
		const int i0 = static_cast<int>(std::floor(s));
		const int i1 = std::min(i0 + 1, side - 1);
		taps[2 * i] = i0 < regionSize ? i0 : -1;
		taps[2 * i + 1] = i1 < regionSize ? i1 : -1;
		frac[i] = s - static_cast<float>(i0);
	}
}

// Calls emit(pixelIndex, r, g, b) for each net input pixel, row by row.
template <typename Emit>
void sampleRegion(const ImageView &frame, const PixelRect &region, int inputSize, int netH, int netW, const int *columns,
		  const float *columnFrac, Emit emit) noexcept
{
	const int side = std::max(region.w, region.h);
	const bool packed = frame.format == PixelFormat::Rgb888 || frame.format == PixelFormat::Bgr888;
	const int red = frame.format == PixelFormat::Bgr888 ? 2 : 0;
	auto fetch = [&](const std::uint8_t *row, int y, int x, float *rgb) {
		if (x < 0 || y < 0) {
			rgb[0] = rgb[1] = rgb[2] = 0.0f;
		} else if (packed) {
			const std::uint8_t *p = row + 3 * static_cast<std::size_t>(region.x + x);
			rgb[0] = p[red], rgb[1] = p[1], rgb[2] = p[2 - red];
		} else {
			std::uint8_t v[3];
			pixelRgb(frame, region.x + x, region.y + y, v);
			rgb[0] = v[0], rgb[1] = v[1], rgb[2] = v[2];
		}
	};
	for (int y = 0; y < netH; ++y) {
		int rows[2];
		float rowFrac;
		resizeTaps(1, region.h, side, inputSize, rows, &rowFrac, y);
		const std::uint8_t *r0 = rows[0] >= 0 ? frame.row(0, region.y + rows[0]) : nullptr;
		const std::uint8_t *r1 = rows[1] >= 0 ? frame.row(0, region.y + rows[1]) : nullptr;
		if (packed) {
			// Packed bytes: the four taps as pointers, the zero padding as a pointer to zeros.
			static constexpr std::uint8_t kZero[3] = {};
			auto at = [&](const std::uint8_t *row, int x) {
				return row && x >= 0 ? row + 3 * static_cast<std::size_t>(region.x + x) : kZero;
			};
			for (int x = 0; x < netW; ++x) {
				const std::uint8_t *tl = at(r0, columns[2 * x]), *tr = at(r0, columns[2 * x + 1]);
				const std::uint8_t *bl = at(r1, columns[2 * x]), *br = at(r1, columns[2 * x + 1]);
				const float fx = columnFrac[x];
				float v[3];
				for (int c = 0; c < 3; ++c) {
					const int ch = c == 1 ? 1 : (c == 0 ? red : 2 - red);
					const float top = tl[ch] + (tr[ch] - tl[ch]) * fx;
					const float bottom = bl[ch] + (br[ch] - bl[ch]) * fx;
					v[c] = top + (bottom - top) * rowFrac;
				}
				emit(static_cast<std::size_t>(y) * netW + x, v);
			}
			continue;
		}
		for (int x = 0; x < netW; ++x) {
			float tl[3], tr[3], bl[3], br[3];
			fetch(r0, rows[0], columns[2 * x], tl);
			fetch(r0, rows[0], columns[2 * x + 1], tr);
			fetch(r1, rows[1], columns[2 * x], bl);
			fetch(r1, rows[1], columns[2 * x + 1], br);
			const float fx = columnFrac[x];
			float v[3];
			for (int c = 0; c < 3; ++c) {
				const float top = tl[c] + (tr[c] - tl[c]) * fx;
				const float bottom = bl[c] + (br[c] - bl[c]) * fx;
				v[c] = top + (bottom - top) * rowFrac;
			}
			emit(static_cast<std::size_t>(y) * netW + x, v);
		}
	}
}

float iou(const FaceBox &a, const FaceBox &b)
{
	const float w = std::max(0.0f, std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x));
	const float h = std::max(0.0f, std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y));
	const float inter = w * h;
	return inter / (a.area() + b.area() - inter);
}

} // namespace

std::optional<PixelRect> searchRegion(const ImageView &frame, const FaceBox *roi) noexcept
{
	if (frame.empty())
		return std::nullopt;
	PixelRect r { 0, 0, frame.width, frame.height };
	if (roi) {
		if (!(std::isfinite(roi->x) && std::isfinite(roi->y) && std::isfinite(roi->w) && std::isfinite(roi->h)))
			return std::nullopt;
		const float x0 = std::max(0.0f, std::floor(roi->x)), y0 = std::max(0.0f, std::floor(roi->y));
		const float x1 = std::min(static_cast<float>(frame.width), std::ceil(roi->x + roi->w));
		const float y1 = std::min(static_cast<float>(frame.height), std::ceil(roi->y + roi->h));
		if (x1 <= x0 || y1 <= y0)
			return std::nullopt;
		r = { static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1 - x0), static_cast<int>(y1 - y0) };
	}
	return r;
}

void detectorInputShape(const PixelRect &region, int inputSize, int &netH, int &netW) noexcept
{
	const int side = std::max(region.w, region.h);
	auto fit = [&](int n) {
		const int scaled = static_cast<int>(std::ceil(static_cast<double>(n) * inputSize / side));
		return std::clamp(roundUpToCells(scaled), 64, inputSize);
	};
	netH = fit(region.h);
	netW = fit(region.w);
}

void sampleDetectorInput(const ImageView &frame, const PixelRect &region, int inputSize, int netH, int netW, float *out) noexcept
{
	const int side = std::max(region.w, region.h);
	int columns[2 * 1024];
	float frac[1024];
	resizeTaps(netW, region.w, side, inputSize, columns, frac);
	sampleRegion(frame, region, inputSize, netH, netW, columns, frac, [&](std::size_t i, const float *v) {
		for (int c = 0; c < 3; ++c)
			out[3 * i + c] = (v[c] - nn::kDetectorMeanRgb[c]) / 255.0f;
	});
}

Result<std::unique_ptr<CnnFaceDetector>> CnnFaceDetector::open(const std::string &modelPath, const CnnFaceDetectorSettings &settings)
{
	const int s = settings.inputSize;
	if (!nn::validDetectorInput(s, s))
		return invalidArgument("face detector input size " + std::to_string(s) + " is not a multiple of 32 in 64..1024");
	if (!(settings.scoreThreshold >= 0.0f && settings.scoreThreshold < 1.0f))
		return invalidArgument("face detector score threshold must be in [0, 1)");
	if (!(settings.iouThreshold > 0.0f && settings.iouThreshold <= 1.0f))
		return invalidArgument("face detector IoU threshold must be in (0, 1]");
	auto model = nn::ModelFile::readFile(modelPath);
	if (!model)
		return model.status();
	auto anchors = nn::readDetectorAnchors(*model);
	if (!anchors)
		return anchors.status();
	auto d = std::unique_ptr<CnnFaceDetector>(new CnnFaceDetector());
	d->settings_ = settings;
	d->anchors_ = *anchors;
	if (settings.float32) {
		auto f = nn::FaceDetectorNetF32::load(*model);
		if (!f)
			return f.status();
		d->f32_ = std::make_unique<nn::FaceDetectorNetF32>(std::move(*f));
		d->inputF32_.resize(static_cast<std::size_t>(s) * s * 3);
	} else {
		auto net = nn::FaceDetectorNetS8::load(*model, settings.kernels ? *settings.kernels : nn::bestKernels(), s, s);
		if (!net)
			return net.status();
		d->s8_ = std::move(*net);
	}
	const nn::DetectorShape shape = nn::DetectorShape::of(s, s);
	const std::size_t cells = static_cast<std::size_t>(shape.cellsH()) * shape.cellsW();
	d->output_.resize(cells * nn::kDetectorOutputStride);
	d->candidates_.resize(cells * nn::kDetectorAnchors);
	d->columns_.resize(2 * static_cast<std::size_t>(s));
	d->columnFrac_.resize(s);
	return d;
}

void CnnFaceDetector::sampleS8(const ImageView &frame, const PixelRect &region, int netH, int netW) noexcept
{
	std::int16_t *q = s8_->input();
	const float k = 1.0f / (255.0f * s8_->inputScale());
	float offset[3];
	for (int c = 0; c < 3; ++c)
		offset[c] = nn::kDetectorMeanRgb[c] * k;
	sampleRegion(frame, region, settings_.inputSize, netH, netW, columns_.data(), columnFrac_.data(),
		     [&](std::size_t i, const float *v) {
			     // |x| ≤ 255 · 128: rounded half away from zero inline (a libm call per value
			     // would double the sampling time).
			     for (int c = 0; c < 3; ++c) {
				     const float x = v[c] * k - offset[c];
				     q[3 * i + c] = nn::saturate16(static_cast<std::int32_t>(x + (x < 0.0f ? -0.5f : 0.5f)));
			     }
		     });
}

int CnnFaceDetector::detect(const ImageView &frame, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept
{
	float scores[64];
	const int n = detectScored(frame, roi, faces, scores, std::min(maxFaces, 64));
	return n;
}

int CnnFaceDetector::detectScored(const ImageView &frame, const FaceBox *roi, FaceBox *faces, float *scores, int maxFaces) noexcept
{
	if (maxFaces <= 0)
		return 0;
	const std::optional<PixelRect> region = searchRegion(frame, roi);
	if (!region)
		return 0;
	const int inputSize = settings_.inputSize;
	int netH = 0, netW = 0;
	detectorInputShape(*region, inputSize, netH, netW);
	const int side = std::max(region->w, region->h);
	resizeTaps(netW, region->w, side, inputSize, columns_.data(), columnFrac_.data());
	if (s8_) {
		sampleS8(frame, *region, netH, netW);
		s8_->run(netH, netW, output_.data());
	} else {
		sampleDetectorInput(frame, *region, inputSize, netH, netW, inputF32_.data());
		f32_->run(inputF32_.data(), netH, netW, output_.data());
	}

	// face-api's extractBoxes: cell (row, col), anchor a → centre (col + σ(tx), row + σ(ty)) cells,
	// size (e^tw · anchor.x, e^th · anchor.y) cells; a cell is 32 net pixels = 32 · side / S
	// region pixels.
	const nn::DetectorShape shape = nn::DetectorShape::of(netH, netW);
	const float cellPx = static_cast<float>(nn::kDetectorCellPixels) * static_cast<float>(side) / static_cast<float>(inputSize);
	int count = 0;
	for (int row = 0; row < shape.cellsH(); ++row)
		for (int col = 0; col < shape.cellsW(); ++col) {
			const float *o =
				output_.data() + (static_cast<std::size_t>(row) * shape.cellsW() + col) * nn::kDetectorOutputStride;
			for (int a = 0; a < nn::kDetectorAnchors; ++a, o += nn::kDetectorBoxValues) {
				const float score = sigmoid(o[4]);
				if (!(score > settings_.scoreThreshold))
					continue;
				const float cx = (static_cast<float>(col) + sigmoid(o[0])) * cellPx;
				const float cy = (static_cast<float>(row) + sigmoid(o[1])) * cellPx;
				const float w = std::exp(o[2]) * anchors_[a][0] * cellPx;
				const float h = std::exp(o[3]) * anchors_[a][1] * cellPx;
				candidates_[count++] = { { region->x + cx - 0.5f * w, region->y + cy - 0.5f * h, w, h }, score };
			}
		}

	// Greedy IoU non-maximum suppression, highest score first (face-api's nonMaxSuppression).
	std::sort(candidates_.begin(), candidates_.begin() + count,
		  [](const Candidate &a, const Candidate &b) { return a.score > b.score; });
	int kept = 0;
	for (int i = 0; i < count; ++i) {
		bool suppressed = false;
		for (int j = 0; j < kept && !suppressed; ++j)
			suppressed = iou(candidates_[j].box, candidates_[i].box) > settings_.iouThreshold;
		if (!suppressed)
			candidates_[kept++] = candidates_[i];
	}

	// Clip to the frame, drop what is left empty, largest first.
	int n = 0;
	for (int i = 0; i < kept; ++i) {
		FaceBox b = candidates_[i].box;
		const float x0 = std::max(0.0f, b.x), y0 = std::max(0.0f, b.y);
		const float x1 = std::min(static_cast<float>(frame.width), b.x + b.w),
			    y1 = std::min(static_cast<float>(frame.height), b.y + b.h);
		if (x1 - x0 < 1.0f || y1 - y0 < 1.0f)
			continue;
		candidates_[n++] = { { x0, y0, x1 - x0, y1 - y0 }, candidates_[i].score };
	}
	std::sort(candidates_.begin(), candidates_.begin() + n,
		  [](const Candidate &a, const Candidate &b) { return a.box.area() > b.box.area(); });
	n = std::min(n, maxFaces);
	for (int i = 0; i < n; ++i) {
		faces[i] = candidates_[i].box;
		scores[i] = candidates_[i].score;
	}
	return n;
}

} // namespace moodcam
