// Loads the face stages' files (landmark model, detector cascade, 3D face model) into pipeline stages.
#pragma once

#include "core/pipeline/stage.hpp"
#include "firmware/config.hpp"

#include <memory>

namespace moodcam {

// The "landmarks" stage, or an error naming the file and what is wrong with it.
Result<std::unique_ptr<Stage>> makeFaceStage(const ModelsConfig &models);
// The "fit" stage (3D face model fitted to the landmarks), or an error naming the file and problem.
Result<std::unique_ptr<Stage>> makeFitStage(const ModelsConfig &models);

} // namespace moodcam
