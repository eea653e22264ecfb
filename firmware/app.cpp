// App: every failure before the first frame is one line on stderr and an exit code; after that,
// the frame loop keeps the output going for live inputs and stops cleanly for files.
#include "firmware/app.hpp"

#include "core/base/error_text.hpp"
#include "firmware/button_control.hpp"
#include "firmware/config.hpp"
#include "firmware/face_models.hpp"
#include "firmware/frame_loop.hpp"
#include "firmware/options.hpp"
#include "firmware/platform_factory.hpp"
#include "firmware/service_monitor.hpp"
#include "firmware/stats_report.hpp"
#include "firmware/thread_worker.hpp"
#include "firmware/trace_writer.hpp"
#include "platform/api/clock.hpp"
#include "platform/file/file_identity.hpp"
#include "platform/file/image_header.hpp"
#include "platform/system/stderr_filter.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

namespace moodcam {

namespace {

constexpr const char *kDefaultConfig = "/etc/moodcam/moodcam.toml";
constexpr const char *kVersion = "0.1.0";

// Set from the signal handler: lock-free atomics only.
std::atomic<FrameLoop *> gLoop { nullptr };
std::atomic<bool> gStopSignal { false };

void onStopSignal(int)
{
	gStopSignal.store(true);
	if (FrameLoop *loop = gLoop.load())
		loop->requestStop();
}

// Every signal that means "the user is done" ends the run cleanly, so a video file gets its index.
// SA_RESTART: a library's write cut by the signal goes on instead of failing with EINTR.
void installStopHandlers()
{
	struct sigaction sa = {};
	sa.sa_handler = onStopSignal;
	sa.sa_flags = SA_RESTART;
	sigemptyset(&sa.sa_mask);
	for (int sig : { SIGINT, SIGTERM, SIGQUIT, SIGUSR1 })
		sigaction(sig, &sa, nullptr);
	// A hang-up ends the run too, unless it was ignored for us (nohup).
	struct sigaction hup = {};
	if (sigaction(SIGHUP, nullptr, &hup) == 0 && hup.sa_handler != SIG_IGN)
		sigaction(SIGHUP, &sa, nullptr);
	// A reader that goes away (`moodcam --stats | head`) makes writes fail with EPIPE, not kill us.
	signal(SIGPIPE, SIG_IGN);
}

// A stop asked for while starting: nothing has been written, every output is as it was.
int stoppedInSetUp(const Config *cfg)
{
	if (!cfg || cfg->log.level >= LogLevel::Info)
		std::fprintf(stderr, "moodcam: stopped by signal before the first frame; outputs untouched\n");
	return kExitOk;
}

int fail(int code, const Status &status)
{
	std::fprintf(stderr, "moodcam: error: %s\n", oneLine(status.message()).c_str());
	return code;
}

void warn(const std::string &text) { std::fprintf(stderr, "moodcam: warning: %s\n", oneLine(text).c_str()); }

void info(const Config &cfg, const std::string &text)
{
	if (cfg.log.level >= LogLevel::Info)
		std::fprintf(stderr, "moodcam: %s\n", oneLine(text).c_str());
}

Result<Config> loadConfig(const Options &options)
{
	std::error_code ec;
	if (options.configPath)
		return loadConfigFile(*options.configPath);
	if (std::filesystem::exists(kDefaultConfig, ec))
		return loadConfigFile(kDefaultConfig);
	return Config {};
}

Status applyOverrides(const Options &o, Config &cfg)
{
	if (o.input)
		cfg.input.source = *o.input;
	if (o.output)
		cfg.output.sink = *o.output;
	if (o.frames)
		cfg.input.frames = *o.frames;
	if (o.expression)
		MOODCAM_TRY(setExpression("--expression", *o.expression, cfg));
	if (o.modelDir) {
		for (std::string *file : { &cfg.models.landmarks, &cfg.models.faceModel, &cfg.models.expressionMaps, &cfg.models.detector })
			*file = (std::filesystem::path(*o.modelDir) / std::filesystem::path(*file).filename()).string();
	}
	if (o.size) {
		MOODCAM_TRY(checkFrameSize("--size", o.size->first, o.size->second));
		cfg.input.width = o.size->first;
		cfg.input.height = o.size->second;
	}
	if (cfg.input.source.empty())
		return invalidArgument("--input '': must not be empty");
	if (cfg.output.sink.empty())
		return invalidArgument("--output '': must not be empty");
	return Status::ok();
}

} // namespace

int runApp(const std::vector<std::string> &args, StderrFilter *filter)
{
	Result<Options> parsed = parseOptions(args);
	if (!parsed)
		return fail(kExitUsage, parsed.status());
	const Options &options = parsed.value();
	if (options.help) {
		std::fputs(usageText(), stdout);
		return kExitOk;
	}
	if (options.version) {
		std::printf("moodcam %s\n", kVersion);
		return kExitOk;
	}

	// The decoders' own limit, for a format whose header we do not read (image_header.hpp): refused
	// before the pixels are allocated.
	setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(kMaxImageSide * kMaxImageSide).c_str(), 0);
	// From here on the stop signals mean "stop cleanly". Set-up looks at them between its steps,
	// each of which is bounded.
	installStopHandlers();
	Result<Config> loaded = loadConfig(options);
	if (!loaded)
		return fail(kExitUsage, loaded.status());
	Config cfg = std::move(loaded.value());
	if (Status s = applyOverrides(options, cfg); !s)
		return fail(kExitUsage, s);
	if (filter)
		filter->showLibraryLines(cfg.log.level >= LogLevel::Debug);
	if (gStopSignal.load())
		return stoppedInSetUp(&cfg);
	// Before anything opens: an output that is the input would destroy it.
	if (Status s = checkOutputIsNotInput(cfg.input.source, cfg.output.sink, "output"); !s)
		return fail(kExitOutput, s);
	if (options.trace) {
		if (Status s = checkOutputIsNotInput(cfg.input.source, *options.trace, "trace"); !s)
			return fail(kExitOutput, s);
		if (Status s = checkOutputIsNotInput(cfg.output.sink, *options.trace, "trace"); !s)
			return fail(kExitOutput, s);
	}

	SteadyClock clock;
	// The log and the controls come first: a camera reports its losses into them.
	const std::unique_ptr<HealthLog> healthLog = makeHealthLog();
	Controls controls;
	controls.target = cfg.effect.expression;
	auto source = makeSource(cfg.input, clock, { healthLog.get(), &controls.cameraLost });
	if (!source)
		return fail(kExitInput, source.status());
	if (Status s = source.value()->open(); !s)
		return fail(kExitInput, s);
	const SourceInfo &in = source.value()->info();
	info(cfg, "input: " + in.description);

	auto sink = makeSink(cfg.output);
	if (!sink)
		return fail(kExitOutput, sink.status());

	// A missing or broken model turns the effect off, never the camera: frames pass through.
	// Live, the person's appearance is solved off the frame thread, so their first frames are not
	// held up; a file waits for it (the same output on every run).
	ThreadWorker worker; // outlives the pipeline, whose fit stage posts to it
	Pipeline pipeline;
	const std::array<std::string, fit::kNumExpressions> *shapeNames = nullptr; // the trace's v columns
	if (auto face = makeFaceStage(cfg.models); face) {
		if (Status s = pipeline.addStage(std::move(face.value())); !s)
			return fail(kExitUsage, s);
		if (auto fit = makeFitStage(cfg.models, in.live ? &worker : nullptr); fit) {
			const fit::FaceModel &model = fit.value()->model(); // the stage, and so the model, lives in the pipeline
			shapeNames = &model.expressionNames;
			if (Status s = pipeline.addStage(std::move(fit.value())); !s)
				return fail(kExitUsage, s);
			std::vector<std::string> mapWarnings;
			auto transform = makeTransformStage(cfg.models, cfg.effect, model, &controls.target, &mapWarnings);
			for (const std::string &w : mapWarnings)
				warn(w);
			if (transform) {
				if (Status s = pipeline.addStage(std::move(transform.value())); !s)
					return fail(kExitUsage, s);
				std::string why;
				auto compositor = makeCompositor(cfg.effect.compositor, &why);
				if (compositor) {
					info(cfg, std::string("compositor: ") + compositor.value()->name() +
							  (why.empty() ? "" : " (" + why + ")"));
					// Live: a frame whose earlier stages ran past their share of the frame goes out unchanged.
					const double skipAfterMs =
						in.live ? std::max(0.0, cfg.budgets.frameMs - cfg.budgets.compositeMs) : 0.0;
					if (Status s = pipeline.addStage(makeCompositeStage(
						    cfg.effect, skipAfterMs, model, std::move(compositor.value()), &controls.passthrough));
					    !s)
						return fail(kExitUsage, s);
				} else {
					warn(compositor.status().message() + "; the face is transformed but not re-rendered");
				}
			} else {
				warn(transform.status().message() + "; the face is tracked but not transformed");
			}
		} else {
			warn(fit.status().message() + "; landmarks only");
		}
	} else {
		warn(face.status().message() + "; frames pass through unchanged");
	}
	FrameLoop loop(*source.value(), pipeline, *sink.value(), clock);
	FrameLoopSettings loopSettings;
	loopSettings.queueDepth = cfg.pipeline.queueDepth;
	loopSettings.maxFrames = cfg.input.frames;
	loopSettings.dropWhenBehind = in.live;
	loopSettings.sideBySide = options.sideBySide;
	// A live run goes on through failed writes (a file run ends at the first): say so as they start and end.
	if (in.live)
		loopSettings.sinkTrouble = [](void *, const char *error) noexcept {
			if (error != nullptr)
				std::fprintf(stderr, "moodcam: warning: output: %s (frames are dropped until it takes them again)\n",
					     error);
			else
				std::fprintf(stderr, "moodcam: output: frames go out again\n");
		};
	// Everything that can refuse comes before the outputs open (they replace an existing file only
	// when the run has made a new one, but a run that cannot start should not get that far).
	if (Status s = loop.configure(loopSettings); !s)
		return fail(kExitInput, s);
	PipelineSettings settings;
	settings.width = in.width;
	settings.height = in.height;
	settings.fps = in.fps;
	settings.target = cfg.effect.expression;
	settings.intensity = static_cast<float>(cfg.effect.intensity);
	if (Status s = pipeline.configure(settings); !s)
		return fail(kExitUsage, s);
	if (gStopSignal.load())
		return stoppedInSetUp(&cfg);

	TraceWriter trace;
	if (options.trace) {
		if (Status s = trace.open(*options.trace, shapeNames, pipeline.outputDelay() > 0, in.fps); !s)
			return fail(kExitOutput, s);
	}
	if (Status s = sink.value()->open({ options.sideBySide ? 2 * in.width : in.width, in.height, in.fps }); !s)
		return fail(kExitOutput, s);
	info(cfg, "output: " + sink.value()->description() + ", expression " + expressionName(cfg.effect.expression));

	// The service manager hears READY=1 once frames flow, and watchdog pings only while they do.
	const std::unique_ptr<ServiceNotifier> notifier = makeNotifier();
	ServiceMonitor monitor(*notifier, *healthLog, loop, controls, { static_cast<double>(cfg.log.healthIntervalS), 1.0 });
	loop.addObserver(&monitor);
	if (options.trace)
		loop.addObserver(&trace);
	// A box without buttons wired (no GPIO chip) is fine; a chip that is there but refuses is not.
	auto buttons = ButtonControl::start(cfg.buttons, controls);
	if (!buttons) {
		if (buttons.status().code() == StatusCode::NotFound || buttons.status().code() == StatusCode::Unavailable)
			info(cfg, "buttons off: " + buttons.status().message());
		else
			warn("buttons off: " + buttons.status().message());
	}
	healthLog->event(ServiceEvent::Started, in.description.c_str());

	gLoop.store(&loop);
	if (gStopSignal.load()) // a signal that came while we were starting up
		loop.requestStop();
	info(cfg, "running");
	const Status ran = loop.run();
	gLoop.store(nullptr);
	if (buttons)
		buttons.value()->stop();
	notifier->stopping();
	// A failed run keeps an output file that was there before as it was.
	const Status closed = ran ? sink.value()->close() : sink.value()->closeAfterFailure();
	if (const std::string summary = sink.value()->summary(); !summary.empty())
		info(cfg, "output: " + summary);
	const Status traced = ran ? trace.close() : trace.closeAfterFailure();
	healthLog->event(ServiceEvent::Stopped, ran ? "done" : ran.message().c_str());

	if (options.stats)
		std::printf("%s\n", statsJson(loop).c_str());
	if (!ran)
		return fail(kExitRuntime, ran);
	if (!closed)
		return fail(kExitOutput, closed);
	if (!traced)
		return fail(kExitOutput, traced);
	info(cfg, "done: " + std::to_string(loop.counters().framesOut.load()) + " frames written" +
			  (gStopSignal.load() ? " (stopped by signal)" : ""));
	return kExitOk;
}

} // namespace moodcam
