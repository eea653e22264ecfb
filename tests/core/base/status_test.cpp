// Status and Result carry the message and the value they were given.
#include "core/base/status.hpp"

#include <gtest/gtest.h>

using namespace moodcam;

namespace {
Status failsWhen(bool bad)
{
	MOODCAM_TRY(bad ? invalidArgument("bad value") : Status::ok());
	return notFound("reached the end");
}
} // namespace

TEST(Status, CarriesCodeAndContext)
{
	const Status s = invalidArgument("width 0").withContext("config 'a.toml'");
	EXPECT_FALSE(s.isOk());
	EXPECT_EQ(s.code(), StatusCode::InvalidArgument);
	EXPECT_EQ(s.message(), "config 'a.toml': width 0");
	EXPECT_TRUE(Status::ok().withContext("x").message().empty());
	EXPECT_STREQ(statusCodeName(StatusCode::NotFound), "not found");
}

TEST(Status, TryReturnsTheFirstFailure)
{
	EXPECT_EQ(failsWhen(true).message(), "bad value");
	EXPECT_EQ(failsWhen(false).message(), "reached the end");
}

TEST(Result, HoldsValueOrStatus)
{
	Result<int> good = 42;
	ASSERT_TRUE(good.isOk());
	EXPECT_EQ(good.value(), 42);
	Result<int> bad = ioError("disk gone");
	EXPECT_FALSE(bad.isOk());
	EXPECT_EQ(bad.status().code(), StatusCode::IoError);
}
