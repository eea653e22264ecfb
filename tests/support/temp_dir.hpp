// A temporary folder removed with everything in it when the test ends.
#pragma once

#include <string>

namespace moodcam::test {

class TempDir
{
public:
	TempDir();
	~TempDir();
	TempDir(const TempDir &) = delete;
	TempDir &operator=(const TempDir &) = delete;
	const std::string &path() const { return path_; }
	std::string operator/(const std::string &name) const { return path_ + "/" + name; }

private:
	std::string path_;
};

} // namespace moodcam::test
