// Model and detector loading for the face stage.
#include "firmware/face_models.hpp"

#include "core/composite/composite_stage.hpp"
#include "core/face/face_stage.hpp"
#include "core/fit/fit_stage.hpp"
#include "core/nn/model_file.hpp"
#include "core/transform/transform_stage.hpp"
#include "platform/vision/face_detectors.hpp"

namespace moodcam {

Result<std::unique_ptr<Stage>> makeFaceStage(const ModelsConfig &models)
{
	auto file = nn::ModelFile::readFile(models.landmarks);
	if (!file)
		return file.status().withContext("landmarks off");
	auto estimator = LandmarkEstimator::load(*file);
	if (!estimator)
		return estimator.status().withContext("landmarks off");
	auto detector = openFaceDetector(models.detector);
	if (!detector)
		return detector.status().withContext("landmarks off");
	return std::unique_ptr<Stage>(std::make_unique<FaceStage>(std::move(*detector), std::move(*estimator)));
}

Result<std::unique_ptr<fit::FitStage>> makeFitStage(const ModelsConfig &models, Worker *worker)
{
	auto file = nn::ModelFile::readFile(models.faceModel);
	if (!file)
		return file.status().withContext("3D fit off");
	auto model = fit::FaceModel::load(*file);
	if (!model)
		return model.status().withContext("3D fit off");
	fit::FitStageSettings s;
	s.worker = worker;
	return std::make_unique<fit::FitStage>(std::make_unique<fit::FaceModel>(std::move(*model)), s);
}

Result<std::unique_ptr<Stage>> makeTransformStage(const ModelsConfig &models, const EffectConfig &effect, const fit::FaceModel &model,
						  const std::atomic<Expression> *target, std::vector<std::string> *warnings)
{
	auto file = nn::ModelFile::readFile(models.expressionMaps);
	if (!file)
		return file.status().withContext("expression transform off");
	auto mapper = transform::ExpressionMapper::load(*file, nn::bestKernels());
	if (!mapper)
		return mapper.status().withContext("expression transform off");
	if (warnings)
		for (Expression t : mapper->incomplete())
			warnings->push_back("expression maps '" + models.expressionMaps + "': '" + expressionName(t) +
					    "' has no generator ('" + transform::pairTensorName(t, "g") + "'); " + expressionName(t) +
					    " is not mapped");
	transform::TransformStageSettings s;
	s.temporal.followSource = transform::eyeMovementShapes(model);
	s.smileShapes = { model.expressionIndex("mouthSmile_L"), model.expressionIndex("mouthSmile_R") };
	s.ungained = transform::squintShapes(model);
	s.transitionMs = effect.transitionMs;
	s.target = target;
	return std::unique_ptr<Stage>(std::make_unique<transform::TransformStage>(
		std::make_unique<transform::ExpressionMapper>(std::move(*mapper)), transform::lipBasis(model), s));
}

std::unique_ptr<Stage> makeCompositeStage(const EffectConfig &effect, double skipAfterMs, const fit::FaceModel &model,
					  std::unique_ptr<composite::Compositor> compositor, const std::atomic<bool> *passthrough)
{
	composite::CompositeStageSettings s;
	s.fadeMs = effect.transitionMs;
	s.skipAfterMs = skipAfterMs;
	s.passthrough = passthrough;
	return std::make_unique<composite::CompositeStage>(model, std::move(compositor), s);
}

} // namespace moodcam
