// moodcam-frame-faces: every face of the real test photos framed as a 1280×720 call, as PNGs.
//
// Usage: moodcam-frame-faces --list photos.json --assets DIR --shared DIR --out DIR [--fraction F] [--size WxH]
// One PNG per face, named <photo>_f<k>.png (faces in the list's order), the face centred and F of
// the frame height (default 1/3). The upstream reference is made from these files
// (tools/eval/faceapi.mjs); the tests make the same frames in memory.
#include "tools/synth/call_framing.hpp"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

int main(int argc, char **argv)
{
	std::string list, assets, shared, out;
	float fraction = 1.0f / 3.0f;
	int width = 1280, height = 720;
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		const char *v = i + 1 < argc ? argv[i + 1] : nullptr;
		if (!v) {
			std::fprintf(stderr, "moodcam-frame-faces: error: %s needs a value\n", a.c_str());
			return 2;
		}
		++i;
		if (a == "--list")
			list = v;
		else if (a == "--assets")
			assets = v;
		else if (a == "--shared")
			shared = v;
		else if (a == "--out")
			out = v;
		else if (a == "--fraction")
			fraction = std::strtof(v, nullptr);
		else if (a == "--size") {
			if (std::sscanf(v, "%dx%d", &width, &height) != 2 || width < 16 || height < 16) {
				std::fprintf(stderr, "moodcam-frame-faces: error: --size '%s': expected WxH\n", v);
				return 2;
			}
		} else {
			std::fprintf(stderr, "moodcam-frame-faces: error: unknown option '%s'\n", a.c_str());
			return 2;
		}
	}
	if (list.empty() || out.empty() || !(fraction > 0.0f && fraction <= 1.0f)) {
		std::fprintf(
			stderr,
			"usage: moodcam-frame-faces --list photos.json --assets DIR --shared DIR --out DIR [--fraction F] [--size WxH]\n");
		return 2;
	}
	const auto photos = moodcam::synth::readRealPhotos(list, assets, shared);
	if (photos.empty()) {
		std::fprintf(stderr, "moodcam-frame-faces: error: '%s': no photos listed (missing or malformed)\n", list.c_str());
		return 1;
	}
	std::filesystem::create_directories(out);
	int failed = 0, written = 0;
	for (const auto &p : photos) {
		const cv::Mat img = cv::imread(p.path, cv::IMREAD_COLOR);
		if (img.empty()) {
			std::fprintf(stderr, "moodcam-frame-faces: error: '%s': cannot read the image\n", p.path.c_str());
			++failed;
			continue;
		}
		for (int k = 0; k < static_cast<int>(p.faces.size()); ++k) {
			const cv::Mat framed = moodcam::synth::frameAsCall(img, p.faces[k].box, fraction, cv::Size(width, height));
			const std::string file = out + "/" + moodcam::synth::framedName(p.path, k) + ".png";
			if (!cv::imwrite(file, framed)) {
				std::fprintf(stderr, "moodcam-frame-faces: error: '%s': cannot write\n", file.c_str());
				++failed;
				continue;
			}
			++written;
		}
	}
	std::printf("%d framed faces written to %s\n", written, out.c_str());
	return failed ? 1 : 0;
}
