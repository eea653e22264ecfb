// Flag parsing: a handful of long options, each value checked where it is read.
#include "firmware/options.hpp"

#include <charconv>

namespace moodcam {

const char *usageText() noexcept
{
	return "usage: moodcam [--config FILE] [--input SOURCE] [--output SINK] [--frames N]\n"
	       "               [--expression NAME] [--size WxH] [--model-dir DIR] [--side-by-side] [--stats]\n"
	       "               [--trace FILE.csv]\n"
	       "               [--help] [--version]\n"
	       "  --config FILE      settings (TOML); default /etc/moodcam/moodcam.toml if it exists\n"
	       "  --input SOURCE     video file, image, folder of images, or test-pattern\n"
	       "  --output SINK      null, video file (.mp4 .avi .mkv .mov), folder/ or frames/%06d.png,\n"
	       "                     v4l2:/dev/videoN (a loopback), hdmi[:/dev/dri/cardN] (scaled on the CPU)\n"
	       "                     or hdmi-gl[:/dev/dri/cardN] (drawn by the GPU)\n"
	       "  --frames N         stop after N frames (0: all)\n"
	       "  --expression NAME  neutral, happy, sad, angry, surprised, disgusted, fearful\n"
	       "  --size WxH         frame size of the pipeline; 0x0 keeps the input's size\n"
	       "  --model-dir DIR    read the model files named in [models] from DIR instead\n"
	       "  --side-by-side     write the input and the output next to each other (twice as wide)\n"
	       "  --stats            at exit, print one JSON object with frame counts, FPS and per-stage times\n"
	       "  --trace FILE.csv   one row per frame: face, pose, tracked and mapped expression, what went out and why\n";
}

namespace {

bool parseInt(const std::string &s, std::int64_t &out)
{
	const char *end = s.data() + s.size();
	auto [ptr, ec] = std::from_chars(s.data(), end, out);
	return ec == std::errc() && ptr == end && !s.empty();
}

} // namespace

Result<Options> parseOptions(const std::vector<std::string> &args)
{
	Options o;
	for (std::size_t i = 0; i < args.size(); ++i) {
		std::string flag = args[i];
		std::string value;
		bool inlineValue = false;
		if (auto eq = flag.find('='); flag.rfind("--", 0) == 0 && eq != std::string::npos) {
			value = flag.substr(eq + 1);
			flag = flag.substr(0, eq);
			inlineValue = true;
		}
		auto takeValue = [&]() -> Status {
			if (inlineValue)
				return Status::ok();
			if (i + 1 >= args.size())
				return invalidArgument(flag + ": needs a value");
			value = args[++i];
			return Status::ok();
		};
		if (flag == "--help" || flag == "-h") {
			o.help = true;
		} else if (flag == "--version") {
			o.version = true;
		} else if (flag == "--stats") {
			o.stats = true;
		} else if (flag == "--side-by-side") {
			o.sideBySide = true;
		} else if (flag == "--config") {
			MOODCAM_TRY(takeValue());
			o.configPath = value;
		} else if (flag == "--input") {
			MOODCAM_TRY(takeValue());
			o.input = value;
		} else if (flag == "--output") {
			MOODCAM_TRY(takeValue());
			o.output = value;
		} else if (flag == "--model-dir") {
			MOODCAM_TRY(takeValue());
			if (value.empty())
				return invalidArgument("--model-dir '': must name a folder");
			o.modelDir = value;
		} else if (flag == "--trace") {
			MOODCAM_TRY(takeValue());
			if (value.empty())
				return invalidArgument("--trace '': must name a file");
			o.trace = value;
		} else if (flag == "--expression") {
			MOODCAM_TRY(takeValue());
			o.expression = value;
		} else if (flag == "--frames") {
			MOODCAM_TRY(takeValue());
			std::int64_t n = 0;
			if (!parseInt(value, n) || n < 0)
				return invalidArgument("--frames '" + value + "': expected a whole number >= 0");
			o.frames = n;
		} else if (flag == "--size") {
			MOODCAM_TRY(takeValue());
			const auto x = value.find('x');
			std::int64_t w = 0, h = 0;
			if (x == std::string::npos || !parseInt(value.substr(0, x), w) || !parseInt(value.substr(x + 1), h) || w < 0 ||
			    h < 0 || w > 4096 || h > 4096)
				return invalidArgument("--size '" + value + "': expected WxH such as 1280x720 (0x0: the input's size)");
			o.size = std::make_pair(static_cast<int>(w), static_cast<int>(h));
		} else {
			return invalidArgument("unknown option '" + args[i] + "' (see --help)");
		}
	}
	return o;
}

} // namespace moodcam
