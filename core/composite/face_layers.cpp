// FaceLayers: posing both meshes, finding the hole loops, placing the region.
#include "core/composite/face_layers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace moodcam::composite {

namespace {

// Every closed boundary loop of the mesh (edges used by one triangle only), each in order.
std::vector<std::vector<int>> boundaryLoops(const fit::FaceModel &model)
{
	std::map<std::pair<int, int>, int> uses;
	for (const render::Triangle &t : model.triangles)
		for (int k = 0; k < 3; ++k) {
			const int a = t[k], b = t[(k + 1) % 3];
			++uses[{ std::min(a, b), std::max(a, b) }];
		}
	std::map<int, std::vector<int>> next;
	for (const auto &[edge, count] : uses)
		if (count == 1) {
			next[edge.first].push_back(edge.second);
			next[edge.second].push_back(edge.first);
		}
	std::vector<std::vector<int>> loops;
	std::map<int, bool> seen;
	for (const auto &[start, neighbours] : next) {
		if (seen[start])
			continue;
		// Walk the loop; a vertex with other than two boundary neighbours breaks it.
		std::vector<int> loop { start };
		seen[start] = true;
		int previous = -1, current = start;
		bool closed = false;
		for (;;) {
			const std::vector<int> &n = next[current];
			if (n.size() != 2)
				break;
			const int step = n[0] != previous ? n[0] : n[1];
			if (step == start) {
				closed = true;
				break;
			}
			if (seen[step])
				break;
			seen[step] = true;
			loop.push_back(step);
			previous = current;
			current = step;
		}
		if (closed && loop.size() >= 3)
			loops.push_back(std::move(loop));
	}
	return loops;
}

// The loop whose centroid is nearest the mean of landmark vertices first..last, if within
// maxDistance (cm); else empty. Several holes never share a loop: a loop is taken once.
std::vector<int> nearestLoop(const fit::FaceModel &model, std::vector<std::vector<int>> &loops, int first, int last, float maxDistance)
{
	Eigen::Vector3f landmarks = Eigen::Vector3f::Zero();
	for (int i = first; i <= last; ++i)
		landmarks += model.neutral[model.landmarkVertices[i]];
	landmarks /= static_cast<float>(last - first + 1);
	std::size_t best = loops.size();
	float bestDistance = std::numeric_limits<float>::infinity();
	for (std::size_t i = 0; i < loops.size(); ++i) {
		Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
		for (int v : loops[i])
			centroid += model.neutral[v];
		centroid /= static_cast<float>(loops[i].size());
		if (const float d = (centroid - landmarks).norm(); d < bestDistance) {
			bestDistance = d;
			best = i;
		}
	}
	if (best == loops.size() || bestDistance > maxDistance)
		return {};
	std::vector<int> loop = std::move(loops[best]);
	loops.erase(loops.begin() + static_cast<std::ptrdiff_t>(best));
	return loop;
}

} // namespace

Result<FaceHoles> findFaceHoles(const fit::FaceModel &model)
{
	std::vector<std::vector<int>> loops = boundaryLoops(model);
	FaceHoles holes;
	// A loop much farther than the mouth's or an eye's size is some other hole.
	holes.mouth = nearestLoop(model, loops, 60, 67, 2.0f);
	if (holes.mouth.empty())
		return notFound("face model: no boundary loop around the mouth (the mesh has no mouth opening)");
	holes.rightEye = nearestLoop(model, loops, 36, 41, 2.0f);
	holes.leftEye = nearestLoop(model, loops, 42, 47, 2.0f);
	return holes;
}

PixelRect alignedRegion(float minX, float minY, float maxX, float maxY, int margin, int multiple, int width, int height) noexcept
{
	if (!(maxX >= minX && maxY >= minY) || width <= 0 || height <= 0 || multiple <= 0)
		return {};
	const auto axis = [&](float lo, float hi, int size, int &start, int &length) {
		const float a = std::floor(lo) - static_cast<float>(margin), b = std::ceil(hi) + 1.0f + static_cast<float>(margin);
		if (b <= 0.0f || a >= static_cast<float>(size)) {
			start = length = 0;
			return;
		}
		const int limit = size / multiple * multiple; // the longest aligned side that fits
		const float wanted = std::min(b - a, static_cast<float>(limit));
		length = std::min(limit, (static_cast<int>(std::ceil(wanted)) + multiple - 1) / multiple * multiple);
		const float centre = 0.5f * (std::max(a, 0.0f) + std::min(b, static_cast<float>(size)));
		start = static_cast<int>(std::lround(centre - 0.5f * static_cast<float>(length)));
		start = std::clamp(start, 0, size - length);
	};
	PixelRect r;
	axis(minX, maxX, width, r.x, r.width);
	axis(minY, maxY, height, r.y, r.height);
	if (r.empty())
		return {};
	return r;
}

Status FaceLayerBuilder::configure(const fit::FaceModel &model, const CompositorSettings &settings)
{
	if (settings.width <= 0 || settings.height <= 0 || settings.levels < 1 || settings.levels > 8)
		return invalidArgument("compositor: frame " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
				       " and pyramid levels " + std::to_string(settings.levels) + " must be positive and 1..8");
	MOODCAM_TRY(source_.configure(model));
	MOODCAM_TRY(target_.configure(model));
	auto holes = findFaceHoles(model);
	if (!holes)
		return holes.status();
	holes_ = std::move(holes.value());
	model_ = &model;
	settings_ = settings;
	return Status::ok();
}

bool FaceLayerBuilder::build(const fit::IdentityVector &identity, const transform::TransformResult &transform,
			     const fit::Appearance &appearance, unsigned appearanceGeneration, float fade, FaceLayers &out) noexcept
{
	fit::FitResult pose;
	pose.rotation = transform.rotation;
	pose.translation = transform.translation;
	pose.focalPx = transform.focalPx;
	source_.pose(identity, transform.source, pose);
	target_.pose(identity, transform.expression, pose);
	const render::Camera camera = fit::PosedFace::camera(pose, settings_.width, settings_.height);

	float minX = std::numeric_limits<float>::infinity(), minY = minX, maxX = -minX, maxY = -minX;
	const auto extend = [&](const Eigen::Vector3f &p) {
		if (!(p.z() > 1e-3f))
			return;
		const float x = camera.focalPx * p.x() / p.z() + camera.cx, y = camera.focalPx * p.y() / p.z() + camera.cy;
		minX = std::min(minX, x), maxX = std::max(maxX, x);
		minY = std::min(minY, y), maxY = std::max(maxY, y);
	};
	for (const Eigen::Vector3f &p : target_.positions())
		extend(p);
	for (const std::vector<int> *loop : { &holes_.mouth, &holes_.rightEye, &holes_.leftEye })
		for (int v : *loop)
			extend(source_.positions()[v]);
	const int multiple = 1 << (settings_.levels - 1);
	// Far outside the frame (a mesh within a hair of the camera plane) counts as nowhere.
	const float far = 4.0f * static_cast<float>(std::max(settings_.width, settings_.height));
	if (!(minX <= maxX) || maxX < 0.0f || maxY < 0.0f || minX > far || minY > far)
		return false;
	minX = std::max(minX, -far), minY = std::max(minY, -far), maxX = std::min(maxX, far), maxY = std::min(maxY, far);
	const PixelRect region = alignedRegion(minX, minY, maxX, maxY, 2 * multiple, multiple, settings_.width, settings_.height);
	if (region.empty())
		return false;

	const fit::FaceModel &m = *model_;
	const render::MeshView target = target_.view(), source = source_.view();
	out.targetPositions = target.positions;
	out.targetNormals = target.normals;
	out.sourcePositions = source.positions;
	out.sourceNormals = source.normals;
	out.triangles = m.triangles;
	out.triangleUvs = m.triangleUvs;
	out.uvs = m.uvs;
	out.holes = { holes_.mouth, holes_.rightEye, holes_.leftEye };
	out.camera = camera;
	out.appearance = &appearance;
	out.appearanceGeneration = appearanceGeneration;
	out.region = region;
	out.fade = fade;
	return true;
}

} // namespace moodcam::composite
