// The ordered list of stages a frame passes through; empty means passthrough.
#pragma once

#include "core/base/clock.hpp"
#include "core/base/fixed_vector.hpp"
#include "core/pipeline/duration_series.hpp"
#include "core/pipeline/stage.hpp"

#include <memory>

namespace moodcam {

class Pipeline
{
public:
	static constexpr std::size_t kMaxStages = 12;

	// Appends a stage; fails when the list is full. Call before configure().
	Status addStage(std::unique_ptr<Stage> stage);
	// Configures every stage in order; the first failure names its stage.
	Status configure(const PipelineSettings &settings);

	// Runs every stage in order, timing each with clock into stageTimes(i). Allocation-free.
	void process(FrameContext &ctx, const Clock &clock) noexcept;

	// Frames between capture and output: the largest delayFrames() of the stages.
	int outputDelay() const noexcept;

	std::size_t stageCount() const noexcept { return stages_.size(); }
	const char *stageName(std::size_t i) const noexcept { return stages_[i]->name(); }
	const Stage &stage(std::size_t i) const noexcept { return *stages_[i]; }
	const DurationSeries &stageTimes(std::size_t i) const noexcept { return times_[i]; }

private:
	FixedVector<std::unique_ptr<Stage>, kMaxStages> stages_;
	DurationSeries times_[kMaxStages];
};

} // namespace moodcam
