// Stage list: configure in order, process in order with per-stage timing.
#include "core/pipeline/pipeline.hpp"

#include <algorithm>
#include <string>

namespace moodcam {

const char *outputReasonName(OutputReason reason) noexcept
{
	switch (reason) {
	case OutputReason::Off:
		return "off";
	case OutputReason::Composited:
		return "composited";
	case OutputReason::NoFace:
		return "no_face";
	case OutputReason::NoFit:
		return "no_fit";
	case OutputReason::Calibrating:
		return "calibrating";
	case OutputReason::Doubted:
		return "doubted";
	case OutputReason::Passthrough:
		return "passthrough";
	case OutputReason::Late:
		return "late";
	case OutputReason::Failed:
		return "failed";
	case OutputReason::LastFrame:
		return "last_frame";
	}
	return "?";
}

Status Pipeline::addStage(std::unique_ptr<Stage> stage)
{
	if (!stage)
		return internalError("null stage");
	const std::string name = stage->name();
	if (!stages_.pushBack(std::move(stage)))
		return invalidArgument("pipeline is full (" + std::to_string(kMaxStages) + " stages); cannot add '" + name + "'");
	return Status::ok();
}

Status Pipeline::configure(const PipelineSettings &settings)
{
	for (auto &stage : stages_)
		MOODCAM_TRY(stage->configure(settings).withContext(std::string("stage '") + stage->name() + "'"));
	return Status::ok();
}

void Pipeline::process(FrameContext &ctx, const Clock &clock) noexcept
{
	const std::int64_t first = clock.nowNs();
	for (std::size_t i = 0; i < stages_.size(); ++i) {
		const std::int64_t start = clock.nowNs();
		ctx.elapsedNs = start - first;
		stages_[i]->process(ctx);
		times_[i].add(clock.nowNs() - start);
	}
}

int Pipeline::outputDelay() const noexcept
{
	int delay = 0;
	for (const auto &stage : stages_)
		delay = std::max(delay, stage->delayFrames());
	return delay;
}

} // namespace moodcam
