// Loads the face stages' files (landmark model, detector cascade, 3D face model, expression maps) into pipeline stages.
#pragma once

#include "core/composite/compositor.hpp"
#include "core/fit/fit_stage.hpp"
#include "core/pipeline/stage.hpp"
#include "firmware/config.hpp"

#include <atomic>
#include <memory>
#include <string>
#include <vector>

namespace moodcam {

// The "landmarks" stage, or an error naming the file and what is wrong with it.
Result<std::unique_ptr<Stage>> makeFaceStage(const ModelsConfig &models);
// The "fit" stage (3D face model fitted to the landmarks), or an error naming the file and problem.
// worker (may be null): where the person's appearance is solved, off the frame thread.
Result<std::unique_ptr<fit::FitStage>> makeFitStage(const ModelsConfig &models, Worker *worker = nullptr);
// The "transform" stage (expression mapping, Eq. 6) for the fit's face model; `target` is the
// selection the buttons change, read per frame; `warnings` gets what the bundle holds only a part of.
Result<std::unique_ptr<Stage>> makeTransformStage(const ModelsConfig &models, const EffectConfig &effect, const fit::FaceModel &model,
						  const std::atomic<Expression> *target, std::vector<std::string> *warnings = nullptr);

// The "composite" stage: the transformed face blended into its frame by `compositor`, with the
// effect's cross-fade and the fail-safe (skipAfterMs > 0: a frame later than that goes out unchanged).
std::unique_ptr<Stage> makeCompositeStage(const EffectConfig &effect, double skipAfterMs, const fit::FaceModel &model,
					  std::unique_ptr<composite::Compositor> compositor, const std::atomic<bool> *passthrough);

} // namespace moodcam
