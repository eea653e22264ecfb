// The per-frame trace (see trace_writer.hpp for the columns).
#include "firmware/trace_writer.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace moodcam {

namespace {
const char *detectionName(TrackState s) noexcept
{
	return s == TrackState::Detected ? "detected" : s == TrackState::Tracked ? "tracked" : "none";
}
} // namespace

TraceWriter::~TraceWriter() { (void)finish(false); }

Status TraceWriter::open(const std::string &path, const std::array<std::string, fit::kNumExpressions> *shapeNames, bool delayed, double fps)
{
	// Written beside the path and put in its place when the run ends (output_file.hpp).
	auto out = OutputFile::create("trace", path);
	if (!out)
		return out.status();
	out_ = std::move(*out);
	const int fd = ::dup(out_.fd());
	file_ = fd >= 0 ? ::fdopen(fd, "w") : nullptr;
	if (!file_) {
		if (fd >= 0)
			::close(fd);
		out_.abandon();
		return ioError("trace '" + path + "': cannot write (" + std::strerror(errno) + ")");
	}
	// A large buffer: a row is about 1 kB, and the pipeline thread writes it.
	std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
	path_ = path;
	shapes_ = shapeNames != nullptr;
	delayed_ = delayed;
	fps_ = fps > 0.0 ? fps : 30.0;
	std::fputs("frame,time_s,face,yaw_deg,pitch_deg,roll_deg,tx_cm,ty_cm,tz_cm,focal_px", file_);
	if (shapes_)
		for (const std::string &n : *shapeNames)
			std::fprintf(file_, ",%s", n.c_str());
	std::fputs(",confidence,detection", file_);
	if (shapes_)
		for (const std::string &n : *shapeNames)
			std::fprintf(file_, ",mapped_%s", n.c_str());
	std::fputs(",output,reason\n", file_);
	if (std::ferror(file_))
		return ioError("trace '" + path + "': cannot write");
	return Status::ok();
}

void TraceWriter::row(const Front &f, const transform::TransformResult *mapped, bool composited, OutputReason reason) noexcept
{
	const fit::FitResult &fit = f.fit;
	std::fprintf(file_, "%llu,%.4f,%d", static_cast<unsigned long long>(f.sequence), static_cast<double>(f.sequence) / fps_,
		     f.face.found ? 1 : 0);
	if (fit.valid)
		std::fprintf(file_, ",%.2f,%.2f,%.2f,%.3f,%.3f,%.3f,%.1f", fit.yawDeg, fit.pitchDeg, fit.rollDeg, fit.translation.x(),
			     fit.translation.y(), fit.translation.z(), fit.focalPx);
	else
		std::fputs(",,,,,,,", file_);
	if (shapes_)
		for (int j = 0; j < fit::kNumExpressions; ++j)
			fit.valid ? std::fprintf(file_, ",%.4f", fit.expression(j)) : std::fputs(",", file_);
	std::fprintf(file_, ",%.3f,%s", f.face.found ? f.face.confidence : 0.0f, detectionName(f.face.state));
	if (shapes_)
		for (int j = 0; j < fit::kNumExpressions; ++j)
			mapped ? std::fprintf(file_, ",%.4f", mapped->expression(j)) : std::fputs(",", file_);
	std::fprintf(file_, ",%s,%s\n", composited ? "composited" : "original", outputReasonName(reason));
	++rows_;
}

void TraceWriter::onFrame(const FrameContext &ctx, std::int64_t) noexcept
{
	if (!file_ || !ctx.frame)
		return;
	const Front now { true, ctx.frame->sequence, ctx.face, ctx.fit };
	if (!delayed_) {
		row(now, nullptr, ctx.effectApplied, ctx.outputReason);
		return;
	}
	// This pass sent out the frame held back from the last one, with v* of that frame.
	if (held_.valid)
		row(held_, ctx.transform.valid ? &ctx.transform : nullptr, ctx.effectApplied, ctx.outputReason);
	held_ = now;
}

Status TraceWriter::finish(bool replace)
{
	if (!file_)
		return Status::ok();
	if (delayed_ && held_.valid)
		row(held_, nullptr, false, OutputReason::LastFrame);
	held_.valid = false;
	const bool bad = std::ferror(file_) != 0;
	const int closed = std::fclose(file_);
	file_ = nullptr;
	if (bad || closed != 0) {
		out_.abandon();
		return ioError("trace '" + path_ + "': cannot write (disk full?)");
	}
	if (rows_ == 0 || (!replace && out_.targetExisted())) { // nothing new, or a failed run's part
		out_.abandon();
		return Status::ok();
	}
	return out_.commit();
}

} // namespace moodcam
