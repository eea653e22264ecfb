// Loads the face front end's files (landmark model, detector cascade) into a pipeline stage.
#pragma once

#include "core/pipeline/stage.hpp"
#include "firmware/config.hpp"

#include <memory>

namespace moodcam {

// The "landmarks" stage, or an error naming the file and what is wrong with it.
Result<std::unique_ptr<Stage>> makeFaceStage(const ModelsConfig &models);

} // namespace moodcam
