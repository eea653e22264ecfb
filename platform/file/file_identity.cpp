// Input and output compared by what they are on the disk (file_identity.hpp).
#include "platform/file/file_identity.hpp"

#include <sys/stat.h>

#include <cctype>
#include <filesystem>
#include <optional>
#include <vector>

namespace moodcam {

namespace fs = std::filesystem;

namespace {

struct FileKey {
	dev_t device = 0;
	ino_t inode = 0;
	bool operator==(const FileKey &) const = default;
};

std::optional<FileKey> keyOf(const fs::path &path)
{
	struct stat st {};
	if (::stat(path.c_str(), &st) != 0) // follows links: a link to the input is the input
		return std::nullopt;
	return FileKey { st.st_dev, st.st_ino };
}

bool isFrameOutput(const std::string &output, std::error_code &ec)
{
	return output.back() == '/' || fs::is_directory(output, ec) || output.find('%') != std::string::npos;
}

} // namespace

bool matchesFramePattern(const std::string &name, const std::string &pattern)
{
	const std::size_t percent = pattern.find('%');
	if (percent == std::string::npos)
		return name == pattern;
	const std::size_t d = pattern.find('d', percent);
	if (d == std::string::npos)
		return false;
	const std::string prefix = pattern.substr(0, percent), suffix = pattern.substr(d + 1);
	if (name.size() < prefix.size() + suffix.size() + 1 || name.compare(0, prefix.size(), prefix) != 0 ||
	    name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
		return false;
	const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
	std::size_t i = number[0] == '-' ? 1 : 0;
	if (i >= number.size())
		return false;
	for (; i < number.size(); ++i)
		if (!std::isdigit(static_cast<unsigned char>(number[i])))
			return false;
	return true;
}

Status checkOutputIsNotInput(const std::string &input, const std::string &output, const char *what)
{
	std::error_code ec;
	if (input.empty() || output.empty() || !fs::exists(input, ec))
		return Status::ok(); // a camera or the test pattern: no file is read
	const auto refuse = [&](const std::string &why) {
		return invalidArgument(std::string(what) + " '" + output + "': " + why + "; choose another " + what);
	};
	// The files the input reads: itself, or the folder and what is in it.
	std::vector<std::pair<FileKey, std::string>> inputs;
	const bool inputFolder = fs::is_directory(input, ec);
	if (auto k = keyOf(input))
		inputs.push_back({ *k, input });
	if (inputFolder)
		for (const auto &e : fs::directory_iterator(input, ec))
			if (auto k = keyOf(e.path()))
				inputs.push_back({ *k, e.path().string() });
	const auto inputNamed = [&](const FileKey &k) -> const std::string * {
		for (const auto &[key, name] : inputs)
			if (key == k)
				return &name;
		return nullptr;
	};

	if (!isFrameOutput(output, ec)) {
		if (auto k = keyOf(output))
			if (const std::string *name = inputNamed(*k))
				return refuse("is the input '" + *name + "' (the same file; a hard or symbolic link counts)");
		return Status::ok();
	}
	// Frames: into a folder, named by a pattern.
	const bool folderOnly = output.back() == '/' || fs::is_directory(output, ec);
	const fs::path folder = folderOnly ? fs::path(output) : fs::path(output).parent_path();
	const std::string pattern = folderOnly ? "frame_%06d.png" : fs::path(output).filename().string();
	const auto folderKey = keyOf(folder.empty() ? fs::path(".") : folder);
	if (!folderKey)
		return Status::ok(); // a folder still to be made holds no input
	if (inputFolder && inputs.front().first == *folderKey)
		return refuse("would write its frames into the input folder '" + input + "'");
	for (const auto &e : fs::directory_iterator(folder.empty() ? fs::path(".") : folder, ec)) {
		if (!matchesFramePattern(e.path().filename().string(), pattern))
			continue;
		if (auto k = keyOf(e.path()))
			if (const std::string *name = inputNamed(*k))
				return refuse("would write a frame over the input '" + *name + "'");
	}
	return Status::ok();
}

} // namespace moodcam
