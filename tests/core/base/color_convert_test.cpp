// Conversions: known colours, round trips, and agreement with OpenCV's BT.601 converters.
#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <random>
#include <vector>

using namespace moodcam;

namespace {

// Smooth content (what a camera sees) so chroma subsampling costs little.
void fillSmooth(const ImageView &rgb, int seed)
{
	for (int y = 0; y < rgb.height; ++y)
		for (int x = 0; x < rgb.width; ++x) {
			std::uint8_t *p = rgb.row(0, y) + 3 * x;
			p[0] = static_cast<std::uint8_t>(40 + 2 * x + seed);
			p[1] = static_cast<std::uint8_t>(30 + 3 * y + seed);
			p[2] = static_cast<std::uint8_t>(60 + x + y + seed);
		}
}

int maxAbsDiff(const std::vector<std::uint8_t> &a, const std::vector<std::uint8_t> &b)
{
	int m = 0;
	for (std::size_t i = 0; i < a.size(); ++i)
		m = std::max(m, std::abs(int(a[i]) - int(b[i])));
	return m;
}

} // namespace

TEST(ColorConvert, WhiteAndBlackHitTheVideoRangeLimits)
{
	OwnedImage rgb(PixelFormat::Rgb888, 2, 2), yuyv(PixelFormat::Yuyv, 2, 2);
	std::fill(rgb.data(), rgb.data() + rgb.bytes().size(), 255);
	ASSERT_TRUE(convertImage(rgb.view(), yuyv.view()));
	EXPECT_EQ(yuyv.bytes()[0], 235);
	EXPECT_EQ(yuyv.bytes()[1], 128);
	EXPECT_EQ(yuyv.bytes()[3], 128);
	std::fill(rgb.data(), rgb.data() + rgb.bytes().size(), 0);
	ASSERT_TRUE(convertImage(rgb.view(), yuyv.view()));
	EXPECT_EQ(yuyv.bytes()[0], 16);
	EXPECT_EQ(yuyv.bytes()[2], 16);
}

TEST(ColorConvert, RgbBgrSwapIsExactAndInvolutive)
{
	OwnedImage rgb(PixelFormat::Rgb888, 6, 4), bgr(PixelFormat::Bgr888, 6, 4), back(PixelFormat::Rgb888, 6, 4);
	fillSmooth(rgb.view(), 5);
	ASSERT_TRUE(convertImage(rgb.view(), bgr.view()));
	EXPECT_EQ(bgr.bytes()[0], rgb.bytes()[2]);
	EXPECT_EQ(bgr.bytes()[2], rgb.bytes()[0]);
	ASSERT_TRUE(convertImage(bgr.view(), back.view()));
	EXPECT_EQ(back.bytes(), rgb.bytes());
}

TEST(ColorConvert, RoundTripsThroughYuvStayClose)
{
	for (PixelFormat yuv : { PixelFormat::Yuyv, PixelFormat::Nv12 }) {
		OwnedImage rgb(PixelFormat::Rgb888, 64, 48), mid(yuv, 64, 48), back(PixelFormat::Rgb888, 64, 48);
		fillSmooth(rgb.view(), 11);
		ASSERT_TRUE(convertImage(rgb.view(), mid.view()));
		ASSERT_TRUE(convertImage(mid.view(), back.view()));
		// 8-bit fixed point plus subsampling of a smooth gradient: a few levels at most.
		EXPECT_LE(maxAbsDiff(rgb.bytes(), back.bytes()), 6) << pixelFormatName(yuv);
	}
}

TEST(ColorConvert, YuvToBgrAgreesWithOpenCv)
{
	const int w = 64, h = 32;
	std::mt19937 rng(7);
	std::uniform_int_distribution<int> luma(16, 235), chroma(16, 240);
	OwnedImage nv12(PixelFormat::Nv12, w, h), yuyv(PixelFormat::Yuyv, w, h), ours(PixelFormat::Bgr888, w, h);
	for (std::size_t i = 0; i < nv12.bytes().size(); ++i)
		nv12.data()[i] = static_cast<std::uint8_t>(i < std::size_t(w * h) ? luma(rng) : chroma(rng));
	ASSERT_TRUE(convertImage(nv12.view(), ours.view()));
	cv::Mat src(h * 3 / 2, w, CV_8UC1, nv12.data()), ref;
	cv::cvtColor(src, ref, cv::COLOR_YUV2BGR_NV12);
	std::vector<std::uint8_t> refBytes(ref.data, ref.data + ref.total() * 3);
	EXPECT_LE(maxAbsDiff(ours.bytes(), refBytes), 2);

	ASSERT_TRUE(convertImage(nv12.view(), yuyv.view()));
	ASSERT_TRUE(convertImage(yuyv.view(), ours.view()));
	cv::Mat packed(h, w, CV_8UC2, yuyv.data());
	cv::cvtColor(packed, ref, cv::COLOR_YUV2BGR_YUYV);
	refBytes.assign(ref.data, ref.data + ref.total() * 3);
	EXPECT_LE(maxAbsDiff(ours.bytes(), refBytes), 2);
}

TEST(ColorConvert, BgrToNv12LumaAgreesWithOpenCv)
{
	const int w = 32, h = 16;
	OwnedImage rgb(PixelFormat::Rgb888, w, h), bgr(PixelFormat::Bgr888, w, h), nv12(PixelFormat::Nv12, w, h);
	fillSmooth(rgb.view(), 3);
	ASSERT_TRUE(convertImage(rgb.view(), bgr.view()));
	ASSERT_TRUE(convertImage(bgr.view(), nv12.view()));
	cv::Mat src(h, w, CV_8UC3, bgr.data()), ref;
	cv::cvtColor(src, ref, cv::COLOR_BGR2YUV_I420);
	int m = 0;
	for (int i = 0; i < w * h; ++i)
		m = std::max(m, std::abs(int(nv12.bytes()[i]) - int(ref.data[i])));
	EXPECT_LE(m, 1);
}

TEST(ColorConvert, YuyvNv12RoundTripKeepsLumaExactly)
{
	OwnedImage rgb(PixelFormat::Rgb888, 16, 8), yuyv(PixelFormat::Yuyv, 16, 8), nv12(PixelFormat::Nv12, 16, 8),
		back(PixelFormat::Yuyv, 16, 8);
	fillSmooth(rgb.view(), 1);
	ASSERT_TRUE(convertImage(rgb.view(), yuyv.view()));
	ASSERT_TRUE(convertImage(yuyv.view(), nv12.view()));
	ASSERT_TRUE(convertImage(nv12.view(), back.view()));
	for (std::size_t i = 0; i < yuyv.bytes().size(); i += 2)
		EXPECT_EQ(back.bytes()[i], yuyv.bytes()[i]);
}

TEST(ColorConvert, HonoursRowStrides)
{
	// A padded source (stride > width) must give the same pixels as a packed one.
	const int w = 8, h = 4;
	OwnedImage packed(PixelFormat::Rgb888, w, h), out1(PixelFormat::Nv12, w, h), out2(PixelFormat::Nv12, w, h);
	fillSmooth(packed.view(), 9);
	std::vector<std::uint8_t> padded(static_cast<std::size_t>(h) * 40, 0xAB);
	ImageView pv = packed.view();
	pv.planes[0] = padded.data();
	pv.strides[0] = 40;
	for (int y = 0; y < h; ++y)
		std::copy(packed.view().row(0, y), packed.view().row(0, y) + 3 * w, pv.row(0, y));
	ASSERT_TRUE(convertImage(packed.view(), out1.view()));
	ASSERT_TRUE(convertImage(pv, out2.view()));
	EXPECT_EQ(out1.bytes(), out2.bytes());
}

TEST(ColorConvert, RefusesMismatchedOrInvalidShapes)
{
	OwnedImage a(PixelFormat::Rgb888, 8, 8), b(PixelFormat::Rgb888, 8, 6);
	EXPECT_FALSE(convertImage(a.view(), b.view()));
	OwnedImage odd(PixelFormat::Rgb888, 7, 4);
	std::vector<std::uint8_t> y(64);
	ImageView yuyv = packedView(y.data(), PixelFormat::Yuyv, 7, 4);
	EXPECT_FALSE(convertImage(odd.view(), yuyv));
	EXPECT_FALSE(convertImage(ImageView {}, a.view()));
}
