// Recording sink: checksums tell frames apart, the scripted failure fires once.
#include "platform/fake/recording_sink.hpp"

#include "core/base/owned_image.hpp"
#include "platform/fake/fake_camera.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace moodcam;

TEST(RecordingSink, RecordsStampsAndFailsWhereScripted)
{
	OwnedImage image(PixelFormat::Bgr888, 32, 8);
	const ImageView &v = image.view();
	RecordingSink sink(8, 1);
	ASSERT_TRUE(sink.open({ 32, 8, 30 }).isOk());
	FakeCamera::drawPattern(v, 5);
	EXPECT_TRUE(sink.write(v));
	EXPECT_FALSE(sink.write(v));
	EXPECT_NE(std::string(sink.lastError()).find("write 1"), std::string::npos);
	FakeCamera::drawPattern(v, 6);
	EXPECT_TRUE(sink.write(v));
	ASSERT_EQ(sink.frames().size(), 2u);
	EXPECT_EQ(sink.frames()[0].stamp, 5u);
	EXPECT_EQ(sink.frames()[1].stamp, 6u);
	EXPECT_NE(sink.frames()[0].checksum, sink.frames()[1].checksum);
}
