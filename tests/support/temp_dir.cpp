// TempDir on mkdtemp.
#include "tests/support/temp_dir.hpp"

#include <cstdlib>
#include <filesystem>

namespace moodcam::test {

TempDir::TempDir()
{
	char name[] = "/tmp/moodcam-test-XXXXXX";
	path_ = mkdtemp(name);
}

TempDir::~TempDir()
{
	std::error_code ec;
	std::filesystem::remove_all(path_, ec);
}

} // namespace moodcam::test
