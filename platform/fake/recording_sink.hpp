// A sink that remembers what it was given (stamps and checksums), with injectable write failures.
#pragma once

#include "platform/api/video_sink.hpp"

#include <atomic>
#include <cstdint>
#include <vector>

namespace moodcam {

struct RecordedFrame {
	std::uint64_t stamp = 0; // FakeCamera::stampOf() of the frame (BGR888 only)
	std::uint64_t checksum = 0; // FNV-1a over the pixels
};

class RecordingSink final : public VideoSink
{
public:
	// Keeps at most capacity records (reserved at open(), so write() never allocates).
	explicit RecordingSink(std::size_t capacity = 4096, std::int64_t failAtWrite = -1) : capacity_(capacity), failAtWrite_(failAtWrite)
	{}

	Status open(const SinkFormat &format) override;
	bool write(const ImageView &frame) noexcept override;
	const char *lastError() const noexcept override { return error_.c_str(); }
	Status close() override
	{
		closed_ = true;
		return Status::ok();
	}
	std::string description() const override { return "recording sink"; }

	const std::vector<RecordedFrame> &frames() const noexcept { return frames_; }
	std::int64_t writes() const noexcept { return writes_.load(); }
	bool closed() const noexcept { return closed_; }

	static std::uint64_t checksum(const ImageView &image) noexcept;

private:
	std::size_t capacity_;
	std::int64_t failAtWrite_;
	std::vector<RecordedFrame> frames_;
	std::atomic<std::int64_t> writes_ { 0 };
	ErrorText error_;
	bool closed_ = false;
};

// Accepts and discards frames.
class NullSink final : public VideoSink
{
public:
	Status open(const SinkFormat &) override { return Status::ok(); }
	bool write(const ImageView &) noexcept override
	{
		++writes_;
		return true;
	}
	const char *lastError() const noexcept override { return ""; }
	Status close() override { return Status::ok(); }
	std::string description() const override { return "null sink"; }
	std::int64_t writes() const noexcept { return writes_; }

private:
	std::int64_t writes_ = 0;
};

} // namespace moodcam
