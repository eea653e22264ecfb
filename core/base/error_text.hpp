// A fixed-size error message for paths that must not allocate (per-frame reads and writes).
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>
#include <string_view>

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
		// One line: a library's text (OpenCV's end in a newline) must not start another.
		for (char &c : text_)
			if (c == '\n' || c == '\r')
				c = ' ';
	}

private:
	char text_[kCapacity] = {};
};

// text as one line of at most max characters: line breaks become spaces, trailing space goes,
// and a longer text is cut, saying how long it was ("... (16777216 bytes)").
inline std::string oneLine(std::string_view text, std::size_t max = 400)
{
	std::string out(text.substr(0, max));
	for (char &c : out)
		if (c == '\n' || c == '\r' || c == '\t')
			c = ' ';
	while (!out.empty() && out.back() == ' ')
		out.pop_back();
	if (text.size() > max)
		out += "... (" + std::to_string(text.size()) + " bytes)";
	return out;
}

} // namespace moodcam
