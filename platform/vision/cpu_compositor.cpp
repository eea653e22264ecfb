// The CPU reference compositor.
#include "platform/vision/cpu_compositor.hpp"

#include "core/composite/cpu_layers.hpp"
#include "platform/vision/laplacian_blend.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace moodcam::composite {

namespace {

cv::Mat topLeft(const cv::Mat &storage, int width, int height) { return storage(cv::Rect(0, 0, width, height)); }

} // namespace

void LaplacianBlender::configure(int maxWidth, int maxHeight, int levels)
{
	levels_ = std::clamp(levels, 1, 8);
	for (int l = 0; l < levels_; ++l) {
		gauss_[l].create(std::max(1, maxHeight >> l), std::max(1, maxWidth >> l), CV_32FC4);
		blended_[l].create(std::max(1, maxHeight >> l), std::max(1, maxWidth >> l), CV_32FC3);
	}
	up4_.create(maxHeight, maxWidth, CV_32FC4);
	up3_.create(maxHeight, maxWidth, CV_32FC3);
}

void LaplacianBlender::blend(const cv::Mat &layers, cv::Mat &result)
{
	const int w = layers.cols, h = layers.rows;
	std::array<cv::Mat, 8> g, r;
	g[0] = layers;
	for (int l = 1; l < levels_; ++l) {
		g[l] = topLeft(gauss_[l], w >> l, h >> l);
		cv::resize(g[l - 1], g[l], g[l].size(), 0.0, 0.0, cv::INTER_AREA); // exact 2×2 means: sides halve exactly
	}
	for (int l = 0; l < levels_; ++l)
		r[l] = l == 0 ? result : topLeft(blended_[l], w >> l, h >> l);
	// Top: R = M ⊙ D.
	const int top = levels_ - 1;
	for (int y = 0; y < r[top].rows; ++y) {
		const cv::Vec4f *gi = g[top].ptr<cv::Vec4f>(y);
		cv::Vec3f *ri = r[top].ptr<cv::Vec3f>(y);
		for (int x = 0; x < r[top].cols; ++x)
			ri[x] = cv::Vec3f(gi[x][0], gi[x][1], gi[x][2]) * gi[x][3];
	}
	// Down the pyramid: R_l = M_l ⊙ (D_l − up(D_l+1)) + up(R_l+1).
	for (int l = top - 1; l >= 0; --l) {
		cv::Mat up4 = topLeft(up4_, g[l].cols, g[l].rows), up3 = topLeft(up3_, g[l].cols, g[l].rows);
		cv::resize(g[l + 1], up4, up4.size(), 0.0, 0.0, cv::INTER_LINEAR);
		cv::resize(r[l + 1], up3, up3.size(), 0.0, 0.0, cv::INTER_LINEAR);
		for (int y = 0; y < g[l].rows; ++y) {
			const cv::Vec4f *gi = g[l].ptr<cv::Vec4f>(y), *ui = up4.ptr<cv::Vec4f>(y);
			const cv::Vec3f *u3 = up3.ptr<cv::Vec3f>(y);
			cv::Vec3f *ri = r[l].ptr<cv::Vec3f>(y);
			for (int x = 0; x < g[l].cols; ++x) {
				const float m = gi[x][3];
				for (int c = 0; c < 3; ++c)
					ri[x][c] = m * (gi[x][c] - ui[x][c]) + u3[x][c];
			}
		}
	}
}

namespace {

class CpuCompositor final : public Compositor
{
public:
	const char *name() const noexcept override { return "cpu"; }
	Status configure(const CompositorSettings &settings) override;
	bool compose(const FaceLayers &layers, ImageView frame) noexcept override;
	const char *lastError() const noexcept override { return error_; }

private:
	CompositorSettings settings_;
	CpuLayers layers_;
	LaplacianBlender blender_;
	cv::Mat result_;
	const char *error_ = "";
};

} // namespace

std::unique_ptr<Compositor> makeCpuCompositor() { return std::make_unique<CpuCompositor>(); }

Status CpuCompositor::configure(const CompositorSettings &settings)
{
	if (settings.levels < 1 || settings.levels > 8)
		return invalidArgument("CPU compositor: pyramid levels " + std::to_string(settings.levels) + " outside 1..8");
	MOODCAM_TRY(layers_.configure(settings));
	blender_.configure(settings.width, settings.height, settings.levels);
	result_.create(settings.height, settings.width, CV_32FC3);
	settings_ = settings;
	return Status::ok();
}

bool CpuCompositor::compose(const FaceLayers &layers, ImageView frame) noexcept
{
	const PixelRect &r = layers.region;
	const int multiple = 1 << (settings_.levels - 1);
	if (frame.format != PixelFormat::Bgr888 || frame.width != settings_.width || frame.height != settings_.height) {
		error_ = "CPU compositor: frame is not Bgr888 of the configured size";
		return false;
	}
	if (r.empty() || r.x < 0 || r.y < 0 || r.x + r.width > frame.width || r.y + r.height > frame.height || r.width % multiple != 0 ||
	    r.height % multiple != 0) {
		error_ = "CPU compositor: region outside the frame or not a multiple of the pyramid's step";
		return false;
	}
	if (!layers.appearance || !layers.appearance->valid) {
		error_ = "CPU compositor: no appearance";
		return false;
	}
	layers_.draw(layers, frame);
	const cv::Mat drawn(r.height, r.width, CV_32FC4, const_cast<float *>(layers_.data()));
	cv::Mat result = topLeft(result_, r.width, r.height);
	blender_.blend(drawn, result);
	const float gain = 255.0f * std::clamp(layers.fade, 0.0f, 1.0f);
	for (int y = 0; y < r.height; ++y) {
		std::uint8_t *row = frame.row(0, r.y + y) + 3 * r.x;
		const cv::Vec3f *ri = result.ptr<cv::Vec3f>(y);
		for (int x = 0; x < r.width; ++x)
			for (int c = 0; c < 3; ++c) {
				const float v = static_cast<float>(row[3 * x + c]) + gain * ri[x][c];
				row[3 * x + c] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 255.0f)));
			}
	}
	error_ = "";
	return true;
}

} // namespace moodcam::composite
