// Config loading: toml++ parses, a small checker walks the known keys and rejects everything else.
#include "firmware/config.hpp"

#include "core/base/error_text.hpp"
#include "platform/file/output_file.hpp"
#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

namespace moodcam {

const char *logLevelName(LogLevel level) noexcept
{
	switch (level) {
	case LogLevel::Error:
		return "error";
	case LogLevel::Warn:
		return "warn";
	case LogLevel::Info:
		return "info";
	case LogLevel::Debug:
		return "debug";
	}
	return "unknown";
}

const char *compositorKindName(CompositorKind kind) noexcept
{
	switch (kind) {
	case CompositorKind::Auto:
		return "auto";
	case CompositorKind::Gles:
		return "gles";
	case CompositorKind::Cpu:
		return "cpu";
	}
	return "unknown";
}

bool operator==(const ButtonAction &a, const ButtonAction &b) { return a.line == b.line && a.action == b.action; }

bool operator==(const Config &a, const Config &b)
{
	const auto &ai = a.input, &bi = b.input;
	const auto &ab = a.budgets, &bb = b.budgets;
	return ai.source == bi.source && ai.width == bi.width && ai.height == bi.height && ai.fps == bi.fps && ai.frames == bi.frames &&
	       ai.realtime == bi.realtime && ai.fit == bi.fit && a.output.sink == b.output.sink && a.output.codec == b.output.codec &&
	       a.output.v4l2Format == b.output.v4l2Format && a.effect.expression == b.effect.expression &&
	       a.effect.intensity == b.effect.intensity && a.effect.transitionMs == b.effect.transitionMs &&
	       a.effect.compositor == b.effect.compositor && a.buttons.chip == b.buttons.chip &&
	       a.buttons.debounceMs == b.buttons.debounceMs && a.buttons.longPressMs == b.buttons.longPressMs &&
	       a.buttons.ledLine == b.buttons.ledLine && a.buttons.map == b.buttons.map && a.models.landmarks == b.models.landmarks &&
	       a.models.faceModel == b.models.faceModel && a.models.expressionMaps == b.models.expressionMaps &&
	       a.models.detector == b.models.detector && a.log.level == b.log.level && a.log.healthIntervalS == b.log.healthIntervalS &&
	       a.log.minFps == b.log.minFps && ab.frameMs == bb.frameMs && ab.detectMs == bb.detectMs && ab.landmarksMs == bb.landmarksMs &&
	       ab.fitMs == bb.fitMs && ab.mlpUs == bb.mlpUs && ab.qpUs == bb.qpUs && ab.compositeMs == bb.compositeMs &&
	       a.pipeline.queueDepth == b.pipeline.queueDepth;
}

namespace {

const char *typeName(const toml::node &n)
{
	switch (n.type()) {
	case toml::node_type::string:
		return "a string";
	case toml::node_type::integer:
		return "an integer";
	case toml::node_type::floating_point:
		return "a number";
	case toml::node_type::boolean:
		return "a boolean";
	case toml::node_type::table:
		return "a table";
	case toml::node_type::array:
		return "an array";
	default:
		return "a date or time";
	}
}

std::string render(const toml::node &n)
{
	std::ostringstream s;
	if (auto v = n.as_string())
		s << '"' << oneLine(v->get(), 60) << '"';
	else if (auto i = n.as_integer())
		s << i->get();
	else if (auto f = n.as_floating_point())
		s << f->get();
	else if (auto b = n.as_boolean())
		s << (b->get() ? "true" : "false");
	return s.str(); // tables, arrays, dates: their type name says enough
}

std::string numberText(double v)
{
	std::ostringstream s;
	s << v;
	return s.str();
}

// Walks one document. The first problem found is kept; later reads are skipped.
class Checker
{
public:
	Checker(const toml::table &root, std::string name) : root_(root), name_(std::move(name)) {}

	// Selects the section that following reads use.
	void section(const char *name)
	{
		section_ = name;
		known_[name];
		table_ = nullptr;
		if (!status_.isOk())
			return;
		const toml::node *n = root_.get(name);
		if (!n)
			return;
		table_ = n->as_table();
		if (!table_)
			fail(std::string(name) + ": expected a table, got " + typeName(*n));
	}

	void text(const char *key, std::string &out, bool allowEmpty = false)
	{
		const toml::node *n = get(key);
		if (!n)
			return;
		if (auto v = n->as_string()) {
			if (!allowEmpty && v->get().empty())
				return fail(path(key) + " = \"\": must not be empty");
			out = v->get();
		} else {
			wrongType(key, "a string", *n);
		}
	}

	void integer(const char *key, std::int64_t &out, std::int64_t min, std::int64_t max, const char *rule = nullptr)
	{
		const toml::node *n = get(key);
		if (!n)
			return;
		auto v = n->as_integer();
		if (!v)
			return wrongType(key, "an integer", *n);
		if (v->get() < min || v->get() > max)
			return fail(path(key) + " = " + render(*n) + ": out of range, " +
				    (rule ? std::string(rule) : "must be " + std::to_string(min) + ".." + std::to_string(max)));
		out = v->get();
	}
	void integer(const char *key, int &out, int min, int max, const char *rule = nullptr)
	{
		std::int64_t v = out;
		integer(key, v, min, max, rule);
		out = static_cast<int>(v);
	}

	// Integers are taken as numbers too ("fps = 30").
	void number(const char *key, double &out, double min, double max, bool minExclusive = false)
	{
		const toml::node *n = get(key);
		if (!n)
			return;
		double v = 0;
		if (auto f = n->as_floating_point())
			v = f->get();
		else if (auto i = n->as_integer())
			v = static_cast<double>(i->get());
		else
			return wrongType(key, "a number", *n);
		if (!std::isfinite(v) || v > max || (minExclusive ? v <= min : v < min))
			return fail(path(key) + " = " + render(*n) + ": out of range, must be " + (minExclusive ? "> " : "") +
				    numberText(min) + (minExclusive ? " and <= " : "..") + numberText(max));
		out = v;
	}

	void boolean(const char *key, bool &out)
	{
		const toml::node *n = get(key);
		if (!n)
			return;
		if (auto b = n->as_boolean())
			out = b->get();
		else
			wrongType(key, "a boolean", *n);
	}

	// A string that must be one of a fixed set; parse returns false for others.
	template <typename T, typename Parse> void choice(const char *key, T &out, Parse parse, const char *allowed)
	{
		std::string s;
		const toml::node *n = get(key);
		if (!n)
			return;
		text(key, s);
		if (!status_.isOk())
			return;
		if (!parse(s, out))
			fail(path(key) + " = \"" + oneLine(s, 60) + "\": unknown value, must be one of " + allowed);
	}

	// The raw node, for arrays the caller walks itself.
	const toml::node *get(const char *key)
	{
		known_[section_].insert(key);
		if (!status_.isOk() || !table_)
			return nullptr;
		return table_->get(key);
	}

	void fail(const std::string &message)
	{
		if (status_.isOk())
			status_ = invalidArgument("config '" + name_ + "': " + message);
	}
	void wrongType(const char *key, const char *expected, const toml::node &n)
	{
		const std::string value = render(n);
		fail(path(key) + ": expected " + std::string(expected) + ", got " + typeName(n) + (value.empty() ? "" : " " + value));
	}
	std::string path(const char *key) const { return section_ + "." + key; }

	// Any key no read asked for is a typo or a setting this version does not have.
	void rejectUnknown()
	{
		for (const auto &[key, node] : root_) {
			const std::string k(key.str());
			auto it = known_.find(k);
			if (it == known_.end())
				return fail("unknown key '" + k + "'");
			if (const toml::table *t = node.as_table())
				for (const auto &[sub, value] : *t)
					if (!it->second.count(std::string(sub.str())))
						return fail("unknown key '" + k + "." + std::string(sub.str()) + "'");
		}
	}

	const Status &status() const { return status_; }

private:
	const toml::table &root_;
	std::string name_;
	std::string section_;
	const toml::table *table_ = nullptr;
	std::map<std::string, std::set<std::string>> known_;
	Status status_;
};

bool parseExpressionString(const std::string &s, Expression &out) { return parseExpression(s.c_str(), out); }

bool parseLogLevel(const std::string &s, LogLevel &out)
{
	for (LogLevel l : { LogLevel::Error, LogLevel::Warn, LogLevel::Info, LogLevel::Debug })
		if (s == logLevelName(l)) {
			out = l;
			return true;
		}
	return false;
}

bool validButtonAction(const std::string &action)
{
	Expression e;
	return action == "next" || action == "passthrough" || parseExpression(action.c_str(), e);
}

void readButtonMap(Checker &c, ButtonsConfig &buttons)
{
	const toml::node *n = c.get("map");
	if (!n)
		return;
	const toml::array *array = n->as_array();
	if (!array)
		return c.wrongType("map", "an array of tables", *n);
	std::vector<ButtonAction> map;
	std::set<int> lines;
	for (std::size_t i = 0; i < array->size(); ++i) {
		const std::string at = "buttons.map[" + std::to_string(i) + "]";
		const toml::table *entry = (*array)[i].as_table();
		if (!entry)
			return c.fail(at + ": expected a table { line = N, action = \"...\" }, got " + typeName((*array)[i]));
		ButtonAction b;
		for (const auto &[key, value] : *entry) {
			const std::string k(key.str());
			if (k == "line") {
				auto v = value.as_integer();
				if (!v)
					return c.fail(at + ".line: expected an integer, got " + typeName(value) + " " + render(value));
				if (v->get() < 0 || v->get() > 1023)
					return c.fail(at + ".line = " + render(value) + ": out of range, must be 0..1023");
				b.line = static_cast<int>(v->get());
			} else if (k == "action") {
				auto v = value.as_string();
				if (!v)
					return c.fail(at + ".action: expected a string, got " + typeName(value) + " " + render(value));
				if (!validButtonAction(v->get()))
					return c.fail(at + ".action = \"" + oneLine(v->get(), 60) +
						      "\": unknown action, must be next, passthrough or one of " + expressionNameList());
				b.action = v->get();
			} else {
				return c.fail("unknown key '" + at + "." + k + "'");
			}
		}
		if (!entry->contains("line") || !entry->contains("action"))
			return c.fail(at + ": needs both 'line' and 'action'");
		if (!lines.insert(b.line).second)
			return c.fail(at + ".line = " + std::to_string(b.line) + ": this line is already mapped");
		map.push_back(b);
	}
	buttons.map = std::move(map);
}

bool parseCompositorKind(const std::string &s, CompositorKind &out)
{
	for (CompositorKind k : { CompositorKind::Auto, CompositorKind::Gles, CompositorKind::Cpu })
		if (s == compositorKindName(k)) {
			out = k;
			return true;
		}
	return false;
}

Result<Config> check(const toml::table &root, const std::string &name)
{
	Config cfg;
	Checker c(root, name);

	c.section("input");
	c.text("source", cfg.input.source);
	c.integer("width", cfg.input.width, 0, 4096);
	c.integer("height", cfg.input.height, 0, 4096);
	c.number("fps", cfg.input.fps, 1.0, 240.0);
	c.integer("frames", cfg.input.frames, 0, 1'000'000'000);
	c.boolean("realtime", cfg.input.realtime);
	c.choice(
		"fit", cfg.input.fit, [](const std::string &s, FrameFit &f) { return parseFrameFit(s.c_str(), f); },
		"crop, letterbox, stretch");
	if (c.status().isOk()) {
		if (Status s = checkFrameSize("input.width x input.height", cfg.input.width, cfg.input.height); !s.isOk())
			c.fail(s.message());
	}

	c.section("output");
	c.text("sink", cfg.output.sink);
	c.text("codec", cfg.output.codec);
	if (c.status().isOk() && cfg.output.codec.size() != 4)
		c.fail("output.codec = \"" + oneLine(cfg.output.codec, 60) + "\": must be a four-character code such as \"mp4v\"");
	std::string v4l2Format = pixelFormatName(cfg.output.v4l2Format);
	c.text("v4l2_format", v4l2Format);
	if (c.status().isOk()) {
		PixelFormat f;
		if (parsePixelFormat(v4l2Format.c_str(), f) && (f == PixelFormat::Yuyv || f == PixelFormat::Nv12))
			cfg.output.v4l2Format = f;
		else
			c.fail("output.v4l2_format = \"" + oneLine(v4l2Format, 60) + "\": must be \"yuyv\" or \"nv12\"");
	}

	c.section("effect");
	c.choice("expression", cfg.effect.expression, parseExpressionString, expressionNameList());
	c.number("intensity", cfg.effect.intensity, 0.0, 1.0);
	c.integer("transition_ms", cfg.effect.transitionMs, 0, 5000);
	c.choice("compositor", cfg.effect.compositor, parseCompositorKind, "auto, gles, cpu");

	c.section("buttons");
	c.text("chip", cfg.buttons.chip);
	c.integer("debounce_ms", cfg.buttons.debounceMs, 1, 500);
	c.integer("long_press_ms", cfg.buttons.longPressMs, 100, 10000);
	c.integer("led_line", cfg.buttons.ledLine, -1, 1023, "must be -1 (none) or 0..1023");
	readButtonMap(c, cfg.buttons);

	c.section("models");
	c.text("landmarks", cfg.models.landmarks);
	c.text("face_model", cfg.models.faceModel);
	c.text("expression_maps", cfg.models.expressionMaps);
	c.text("detector", cfg.models.detector);

	c.section("log");
	c.choice("level", cfg.log.level, parseLogLevel, "error, warn, info, debug");
	c.integer("health_interval_s", cfg.log.healthIntervalS, 1, 3600);
	c.number("min_fps", cfg.log.minFps, 0.0, 240.0);

	c.section("budgets");
	c.number("frame_ms", cfg.budgets.frameMs, 0.0, 10000.0, true);
	c.number("detect_ms", cfg.budgets.detectMs, 0.0, 10000.0, true);
	c.number("landmarks_ms", cfg.budgets.landmarksMs, 0.0, 10000.0, true);
	c.number("fit_ms", cfg.budgets.fitMs, 0.0, 10000.0, true);
	c.number("mlp_us", cfg.budgets.mlpUs, 0.0, 1e6, true);
	c.number("qp_us", cfg.budgets.qpUs, 0.0, 1e6, true);
	c.number("composite_ms", cfg.budgets.compositeMs, 0.0, 10000.0, true);

	c.section("pipeline");
	c.integer("queue_depth", cfg.pipeline.queueDepth, 1, 8);

	c.rejectUnknown();
	if (!c.status().isOk())
		return c.status();
	return cfg;
}

} // namespace

Result<Config> loadConfigText(const std::string &text, const std::string &name)
{
	toml::table root;
	try {
		root = toml::parse(text, name);
	} catch (const toml::parse_error &e) {
		const auto &where = e.source().begin;
		return invalidArgument("config '" + name + "' line " + std::to_string(where.line) + ", column " +
				       std::to_string(where.column) + ": " + std::string(e.description()));
	}
	return check(root, name);
}

Result<Config> loadConfigFile(const std::string &path)
{
	// Only a regular file of a bounded size: a device (/dev/zero) or a pipe would be read without
	// end. O_NONBLOCK: opening a FIFO must not wait for a writer.
	const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
	if (fd < 0)
		return errno == ENOENT ? notFound("config '" + path + "': no such file")
				       : ioError("config '" + path + "': cannot open for reading: " + describeFileError(errno));
	struct Closer {
		int fd;
		~Closer() { ::close(fd); }
	} closer { fd };
	struct stat st {};
	if (::fstat(fd, &st) != 0)
		return ioError("config '" + path + "': " + describeFileError(errno));
	if (S_ISDIR(st.st_mode))
		return invalidArgument("config '" + path + "': is a folder, expected a TOML file");
	if (!S_ISREG(st.st_mode))
		return invalidArgument("config '" + path + "': not a regular file (a device, pipe or socket), expected a TOML file");
	if (st.st_size > kMaxConfigBytes)
		return invalidArgument("config '" + path + "': " + std::to_string(st.st_size) + " bytes, larger than the " +
				       std::to_string(kMaxConfigBytes / 1024) + " KiB a config may have");
	// The file may grow while it is read: never past the limit.
	std::string text(static_cast<std::size_t>(kMaxConfigBytes) + 1, '\0');
	std::size_t got = 0;
	while (got < text.size()) {
		const ssize_t n = retryOnEintr([&] { return ::read(fd, text.data() + got, text.size() - got); });
		if (n < 0)
			return ioError("config '" + path + "': cannot read: " + describeFileError(errno));
		if (n == 0)
			break;
		got += static_cast<std::size_t>(n);
	}
	if (got > static_cast<std::size_t>(kMaxConfigBytes))
		return invalidArgument("config '" + path + "': larger than the " + std::to_string(kMaxConfigBytes / 1024) +
				       " KiB a config may have");
	text.resize(got);
	return loadConfigText(text, path);
}

Status checkFrameSize(const std::string &what, int width, int height)
{
	const std::string size = std::to_string(width) + "x" + std::to_string(height);
	if ((width == 0) != (height == 0))
		return invalidArgument(what + " = " + size + ": set both to 0 (the input's size) or both to a size");
	if (width != 0 && (width < 16 || height < 16 || width > 4096 || height > 4096 || width % 2 || height % 2))
		return invalidArgument(what + " = " + size + ": must be even and within 16x16..4096x4096");
	return Status::ok();
}

Status setExpression(const std::string &what, const std::string &value, Config &config)
{
	if (!parseExpression(value.c_str(), config.effect.expression))
		return invalidArgument(what + " '" + oneLine(value, 60) + "': unknown expression, must be one of " + expressionNameList());
	return Status::ok();
}

} // namespace moodcam
