// Image geometry: plane sizes and strides per format, copies that honour strides.
#include "core/base/image.hpp"
#include "core/base/owned_image.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace moodcam;

TEST(Image, BytesPerFormat)
{
	EXPECT_EQ(imageBytes(PixelFormat::Rgb888, 1280, 720), 1280u * 720 * 3);
	EXPECT_EQ(imageBytes(PixelFormat::Yuyv, 1280, 720), 1280u * 720 * 2);
	EXPECT_EQ(imageBytes(PixelFormat::Nv12, 1280, 720), 1280u * 720 * 3 / 2);
	EXPECT_EQ(planeCount(PixelFormat::Nv12), 2);
	EXPECT_EQ(planeRows(PixelFormat::Nv12, 720, 1), 360);
}

TEST(Image, SizeRulesOfSubsampledFormats)
{
	EXPECT_TRUE(sizeValidFor(PixelFormat::Bgr888, 7, 5));
	EXPECT_FALSE(sizeValidFor(PixelFormat::Yuyv, 7, 4));
	EXPECT_TRUE(sizeValidFor(PixelFormat::Yuyv, 8, 5));
	EXPECT_FALSE(sizeValidFor(PixelFormat::Nv12, 8, 5));
	EXPECT_FALSE(sizeValidFor(PixelFormat::Bgr888, 0, 5));
}

TEST(Image, ParsesFormatNamesCaseInsensitively)
{
	PixelFormat f = PixelFormat::Rgb888;
	EXPECT_TRUE(parsePixelFormat("NV12", f));
	EXPECT_EQ(f, PixelFormat::Nv12);
	EXPECT_TRUE(parsePixelFormat("yuyv", f));
	EXPECT_EQ(f, PixelFormat::Yuyv);
	EXPECT_FALSE(parsePixelFormat("nv1", f));
	EXPECT_FALSE(parsePixelFormat("nv122", f));
}

TEST(Image, CopyBetweenDifferentStrides)
{
	std::vector<std::uint8_t> a(4 * 10), b(4 * 16, 0);
	for (std::size_t i = 0; i < a.size(); ++i)
		a[i] = static_cast<std::uint8_t>(i);
	const ImageView src = packedView(a.data(), PixelFormat::Yuyv, 4, 4); // 8 bytes a row
	ImageView dst = src;
	dst.planes[0] = b.data();
	dst.strides[0] = 16;
	copyImage(src, dst);
	for (int y = 0; y < 4; ++y)
		for (int x = 0; x < 8; ++x)
			EXPECT_EQ(b[y * 16 + x], a[y * 8 + x]);
	EXPECT_EQ(b[8], 0); // padding untouched
}

TEST(OwnedImage, MovingKeepsThePixelsAndTheView)
{
	OwnedImage a(PixelFormat::Nv12, 8, 4);
	ASSERT_EQ(a.bytes().size(), 48u);
	a.data()[0] = 42;
	const std::uint8_t *pixels = a.view().planes[0];
	OwnedImage b(std::move(a));
	EXPECT_EQ(b.view().planes[0], pixels);
	EXPECT_EQ(b.view().planes[1], pixels + 32);
	EXPECT_EQ(b.view().planes[0][0], 42);
	EXPECT_TRUE(a.view().empty()) << "the moved-from image must not point at b's pixels";

	OwnedImage c(PixelFormat::Bgr888, 2, 2);
	c = std::move(b);
	EXPECT_EQ(c.view().planes[0], pixels);
	EXPECT_TRUE(b.view().empty());
	EXPECT_EQ(c.view().format, PixelFormat::Nv12);
}
