// The face model the build ships (MOODCAM_MODEL_DIR/face_model.mcm), for tests that need a real mesh.
#pragma once

#include "core/fit/face_model.hpp"
#include "core/nn/model_file.hpp"

#include <filesystem>
#include <memory>
#include <string>

namespace moodcam::test {

inline const std::string kShippedFaceModel = std::string(MOODCAM_MODEL_DIR) + "/face_model.mcm";

// Null when the model is not built (a build without the assets) or does not load.
inline std::unique_ptr<fit::FaceModel> loadShippedFaceModel()
{
	if (!std::filesystem::exists(kShippedFaceModel))
		return nullptr;
	auto file = nn::ModelFile::readFile(kShippedFaceModel);
	auto model = file ? fit::FaceModel::load(*file) : Result<fit::FaceModel>(file.status());
	return model ? std::make_unique<fit::FaceModel>(std::move(*model)) : nullptr;
}

} // namespace moodcam::test
