// Model and detector loading for the face stage.
#include "firmware/face_models.hpp"

#include "core/face/face_stage.hpp"
#include "core/fit/fit_stage.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cascade_face_detector.hpp"

namespace moodcam {

Result<std::unique_ptr<Stage>> makeFaceStage(const ModelsConfig &models)
{
	auto file = nn::ModelFile::readFile(models.landmarks);
	if (!file)
		return file.status().withContext("landmarks off");
	auto estimator = LandmarkEstimator::load(*file);
	if (!estimator)
		return estimator.status().withContext("landmarks off");
	auto detector = CascadeFaceDetector::open(models.detector);
	if (!detector)
		return detector.status().withContext("landmarks off");
	return std::unique_ptr<Stage>(std::make_unique<FaceStage>(std::move(*detector), std::move(*estimator)));
}

Result<std::unique_ptr<Stage>> makeFitStage(const ModelsConfig &models)
{
	auto file = nn::ModelFile::readFile(models.faceModel);
	if (!file)
		return file.status().withContext("3D fit off");
	auto model = fit::FaceModel::load(*file);
	if (!model)
		return model.status().withContext("3D fit off");
	return std::unique_ptr<Stage>(std::make_unique<fit::FitStage>(std::make_unique<fit::FaceModel>(std::move(*model))));
}

} // namespace moodcam
