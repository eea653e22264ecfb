// File-name classification shared by the file sources, sinks and the platform factory.
#include "platform/file/file_names.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iterator>

namespace moodcam {

std::string lowerExtension(const std::string &path)
{
	std::string ext = std::filesystem::path(path).extension().string();
	std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
	return ext;
}

bool isImagePath(const std::string &path)
{
	static const char *const kExt[] = { ".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff", ".webp" };
	const std::string ext = lowerExtension(path);
	return std::any_of(std::begin(kExt), std::end(kExt), [&](const char *e) { return ext == e; });
}

bool isVideoPath(const std::string &path)
{
	const std::string ext = lowerExtension(path);
	return ext == ".mp4" || ext == ".avi" || ext == ".mkv" || ext == ".mov";
}

} // namespace moodcam
