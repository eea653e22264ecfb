// Every setting the box has, loaded from TOML and checked; flags override the file.
#pragma once

#include "core/base/expression.hpp"
#include "core/base/image.hpp"
#include "core/base/status.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace moodcam {

struct InputConfig {
	// A video file, an image (repeated), a folder of images, or "test-pattern".
	std::string source = "test-pattern";
	int width = 1280; // 0: the input's own size
	int height = 720;
	double fps = 30.0;
	std::int64_t frames = 0; // 0: all (a still image: endless)
	bool realtime = false; // pace a file at fps and drop when behind, as a camera would
	FrameFit fit = FrameFit::Crop; // a file, or a camera, of another shape than width x height
};

struct OutputConfig {
	// "null", "v4l2:/dev/videoN" (a v4l2loopback node), a video file (.mp4, .avi, .mkv, .mov), a
	// folder ending in '/' or a "%06d.png" pattern.
	std::string sink = "null";
	std::string codec = "mp4v";
	PixelFormat v4l2Format = PixelFormat::Yuyv; // what a v4l2 output sends: yuyv or nv12
};

// Who re-renders and blends the face: the GPU (GLES through EGL), the CPU reference, or the GPU
// when an EGL display opens and the CPU otherwise.
enum class CompositorKind { Auto, Gles, Cpu };
const char *compositorKindName(CompositorKind kind) noexcept;

struct EffectConfig {
	Expression expression = Expression::Neutral;
	double intensity = 1.0; // 0: source expression, 1: full target
	int transitionMs = 300; // cross-fade when the target or the effect changes
	CompositorKind compositor = CompositorKind::Auto;
};

struct ButtonAction {
	int line = 0;
	std::string action; // an expression name, "next" or "passthrough"
};

struct ButtonsConfig {
	std::string chip = "gpiochip0";
	int debounceMs = 20;
	int longPressMs = 1000;
	int ledLine = -1; // -1: no status LED
	std::vector<ButtonAction> map = { { 17, "happy" }, { 27, "sad" }, { 22, "angry" }, { 23, "surprised" }, { 24, "next" } };
};

struct ModelsConfig {
	std::string landmarks = "/usr/share/moodcam/models/landmarks.mcm";
	std::string faceModel = "/usr/share/moodcam/models/face_model.mcm";
	std::string expressionMaps = "/usr/share/moodcam/models/expression_maps.mcm";
	// A .mcm model (the CNN) or an OpenCV .xml cascade.
	std::string detector = "/usr/share/moodcam/models/detector.mcm";
};

enum class LogLevel { Error, Warn, Info, Debug };
const char *logLevelName(LogLevel level) noexcept;

struct LogConfig {
	LogLevel level = LogLevel::Info;
	int healthIntervalS = 10;
	double minFps = 20.0; // the health check fails below this
};

// Per-stage time budgets; a stage over its budget makes the frame go out unchanged.
struct BudgetsConfig {
	double frameMs = 33.0;
	double detectMs = 8.0;
	double landmarksMs = 2.5;
	double fitMs = 1.5;
	double mlpUs = 10.0;
	double qpUs = 50.0;
	double compositeMs = 15.0;
};

struct PipelineConfig {
	int queueDepth = 2;
};

struct Config {
	InputConfig input;
	OutputConfig output;
	EffectConfig effect;
	ButtonsConfig buttons;
	ModelsConfig models;
	LogConfig log;
	BudgetsConfig budgets;
	PipelineConfig pipeline;
};

bool operator==(const ButtonAction &a, const ButtonAction &b);
bool operator==(const Config &a, const Config &b);

// Reads a TOML file over the defaults. Unknown keys, wrong types and out-of-range values are
// errors that name the file, the key, the value and the reason.
// A regular file of at most kMaxConfigBytes.
inline constexpr long kMaxConfigBytes = 1 << 20;
Result<Config> loadConfigFile(const std::string &path);
// The same from TOML text; name stands in for the file name in messages.
Result<Config> loadConfigText(const std::string &text, const std::string &name);

// 0x0 (the input's size) or an even size within 16x16..4096x4096.
Status checkFrameSize(const std::string &what, int width, int height);

// Checks one setting given on the command line ("--expression", "bogus") and stores it.
Status setExpression(const std::string &what, const std::string &value, Config &config);

} // namespace moodcam
