// Posing the face model's mesh.
#include "core/fit/posed_face.hpp"

namespace moodcam::fit {

Status PosedFace::configure(const FaceModel &model)
{
	if (Status s = model.validate(); !s)
		return s.withContext("posed face");
	MOODCAM_TRY(spread_.configure(model));
	model_ = &model;
	identity_.assign(model.identityCount, 0.0f);
	expression_.assign(kNumExpressions, 0.0f);
	shape_.assign(model.vertexCount, Eigen::Vector3f::Zero());
	positions_.assign(model.vertexCount, Eigen::Vector3f::Zero());
	normals_.assign(model.vertexCount, Eigen::Vector3f::Zero());
	return {};
}

void PosedFace::pose(const IdentityVector &identity, const ExpressionVector &expression, const FitResult &fit,
		     const LandmarkOffsets *neutral) noexcept
{
	for (int i = 0; i < model_->identityCount; ++i)
		identity_[i] = identity(i);
	for (int j = 0; j < kNumExpressions; ++j)
		expression_[j] = expression(j);
	deformMesh(*model_, identity_, expression_, shape_);
	if (neutral)
		spread_.add(*neutral, shape_);
	for (std::size_t k = 0; k < shape_.size(); ++k)
		positions_[k] = fit.rotation * shape_[k] + fit.translation;
	render::computeVertexNormals(positions_, model_->triangles, normals_);
}

render::Camera PosedFace::camera(const FitResult &fit, int width, int height) noexcept
{
	return { fit.focalPx, 0.5f * static_cast<float>(width - 1), 0.5f * static_cast<float>(height - 1), width, height };
}

render::MeshView PosedFace::view() const noexcept { return { positions_, normals_, model_->triangles, model_->triangleUvs, model_->uvs }; }

} // namespace moodcam::fit
