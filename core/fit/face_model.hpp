// The linear 3D face model the fitter and the renderer share (ICT Face Model Light, face region).
//
// M = N + Σ_i u_i ΔI_i + Σ_j v_j ΔE_j (paper Eq. 1 in delta-blendshape form): N [V×3] the neutral
// mesh in cm (+y up, +z out of the face), ΔI_i [V×3] identity modes in units of one standard
// deviation, ΔE_j [V×3] expression deltas with 0 ≤ v_j ≤ 1.
#pragma once

#include "core/base/status.hpp"
#include "core/face/face_types.hpp"
#include "core/nn/model_file.hpp"
#include "core/render/mesh.hpp"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace moodcam::fit {

inline constexpr int kNumExpressions = 53;
inline constexpr int kMaxIdentityModes = 100;
inline constexpr int kDefaultIdentityModes = 50;
inline constexpr int kNumKeyLipVertices = 4;
// The jaw landmarks 0..16 slide along the face's silhouette; each has a row of candidate vertices.
inline constexpr int kNumContourLandmarks = 17;
inline constexpr int kMaxContourCandidates = 24;
inline constexpr std::uint32_t kFaceModelVersion = 1;
inline constexpr std::size_t kMaxExpressionName = 32;

struct FaceModel {
	int vertexCount = 0;
	int identityCount = 0;
	std::vector<Eigen::Vector3f> neutral; // [V]
	std::vector<Eigen::Vector3f> expressionDeltas; // [kNumExpressions × V], shape-major
	std::vector<Eigen::Vector3f> identityDeltas; // [identityCount × V], mode-major
	std::vector<Eigen::Vector2f> uvs; // [U]
	std::vector<render::Triangle> triangles; // quads split in two, counter-clockwise from outside
	std::vector<render::Triangle> triangleUvs;
	std::array<int, kNumLandmarks> landmarkVertices {};
	// Row j: vertices of landmark j's contour row, from the face's front towards its side; -1 pads.
	std::array<std::array<int, kMaxContourCandidates>, kNumContourLandmarks> contourCandidates {};
	std::array<int, kNumKeyLipVertices> keyLipVertices {};
	std::array<std::string, kNumExpressions> expressionNames;

	const Eigen::Vector3f &expressionDelta(int shape, int vertex) const noexcept
	{
		return expressionDeltas[static_cast<std::size_t>(shape) * vertexCount + vertex];
	}
	const Eigen::Vector3f &identityDelta(int mode, int vertex) const noexcept
	{
		return identityDeltas[static_cast<std::size_t>(mode) * vertexCount + vertex];
	}
	// Index of a shape by its ARKit name, or -1.
	int expressionIndex(std::string_view name) const noexcept;

	// Checks sizes, index ranges and finiteness; the message names what is wrong.
	Status validate() const;
	// Writes the model's tensors ("face/...") into a model file.
	Status store(nn::ModelFile &file) const;
	// Reads and validates a model written by store(); keeps at most maxIdentityModes modes.
	static Result<FaceModel> load(const nn::ModelFile &file, int maxIdentityModes = kMaxIdentityModes);
};

// The neutral mesh deformed by identity u (first n entries) and expression v, into out [V].
void deformMesh(const FaceModel &model, std::span<const float> identity, std::span<const float> expression,
		std::span<Eigen::Vector3f> out) noexcept;

} // namespace moodcam::fit
