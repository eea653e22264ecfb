// A fixed-size error message for paths that must not allocate (per-frame reads and writes).
#pragma once

#include <cstdarg>
#include <cstdio>

namespace moodcam {

class ErrorText
{
public:
	static constexpr int kCapacity = 256;

	void clear() noexcept { text_[0] = '\0'; }
	bool empty() const noexcept { return text_[0] == '\0'; }
	const char *c_str() const noexcept { return text_; }

	// printf-style; output longer than kCapacity is cut.
	[[gnu::format(printf, 2, 3)]] void set(const char *format, ...) noexcept
	{
		va_list args;
		va_start(args, format);
		std::vsnprintf(text_, sizeof(text_), format, args);
		va_end(args);
	}

private:
	char text_[kCapacity] = {};
};

} // namespace moodcam
