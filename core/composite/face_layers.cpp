// FaceLayers: posing both meshes, finding the hole loops, placing the region.
#include "core/composite/face_layers.hpp"

#include "core/render/spherical_harmonics.hpp"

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

// Where the drawn mouth interior may show on the mesh: the vertices fewer edges from the mouth hole
// than the outer-lip landmarks (48–59) are, weight 1 up to two rings short of them and fading to 0
// there. The lips seen by the camera may part wider than the fitted mesh's inner lips, so the
// interior's own edge, between those lips, is what bounds it; this only keeps it off the skin.
Status mouthLining(const fit::FaceModel &model, const std::vector<int> &loop, std::vector<float> &lining)
{
	std::vector<std::vector<int>> neighbours(static_cast<std::size_t>(model.vertexCount));
	for (const render::Triangle &t : model.triangles)
		for (int k = 0; k < 3; ++k) {
			neighbours[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
			neighbours[static_cast<std::size_t>(t[(k + 1) % 3])].push_back(t[k]);
		}
	std::vector<int> rings(static_cast<std::size_t>(model.vertexCount), -1), queue;
	for (int v : loop) {
		rings[static_cast<std::size_t>(v)] = 0;
		queue.push_back(v);
	}
	for (std::size_t i = 0; i < queue.size(); ++i)
		for (int n : neighbours[static_cast<std::size_t>(queue[i])])
			if (rings[static_cast<std::size_t>(n)] < 0) {
				rings[static_cast<std::size_t>(n)] = rings[static_cast<std::size_t>(queue[i])] + 1;
				queue.push_back(n);
			}
	int lips = std::numeric_limits<int>::max();
	for (int i = 48; i <= 59; ++i) {
		const int r = rings[static_cast<std::size_t>(model.landmarkVertices[i])];
		if (r < 0)
			return invalidArgument("face model: lip landmark " + std::to_string(i) + " is not joined to the mouth opening");
		lips = std::min(lips, r);
	}
	lining.assign(static_cast<std::size_t>(model.vertexCount), 0.0f);
	for (std::size_t v = 0; v < rings.size(); ++v)
		if (rings[v] >= 0 && rings[v] < lips)
			lining[v] = std::min(1.0f, 0.5f * static_cast<float>(lips - rings[v]));
	return Status::ok();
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
	MOODCAM_TRY(mouthLining(model, holes_.mouth, mouthLining_));
	skinKnown_ = false;
	model_ = &model;
	settings_ = settings;
	return Status::ok();
}

bool FaceLayerBuilder::build(const fit::IdentityVector &identity, const transform::TransformResult &transform,
			     const fit::Appearance &appearance, unsigned appearanceGeneration, float fade, FaceLayers &out,
			     const Landmarks *seen, const fit::LandmarkOffsets *neutral) noexcept
{
	fit::FitResult pose;
	pose.rotation = transform.rotation;
	pose.translation = transform.translation;
	pose.focalPx = transform.focalPx;
	source_.pose(identity, transform.source, pose, neutral);
	target_.pose(identity, transform.expression, pose, neutral);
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
	out.mouthLining = mouthLining_;
	setMouthInterior(camera, appearance, appearanceGeneration, seen, out.mouth);
	out.camera = camera;
	out.appearance = &appearance;
	out.appearanceGeneration = appearanceGeneration;
	out.region = region;
	out.fade = fade;
	return true;
}

// The drawn interior starts once the target's inner lips part this much more than the source's
// (mean of the three gaps 61–67, 62–66, 63–65), as a share of the mouth's width, and fully
// replaces the warped source this much later. A smile's parting stays below the start. Speech
// opens the source's own mouth, whose inside the warp keeps.
constexpr float kInteriorStart = 0.2f, kFullInterior = 0.15f;
// The upper teeth show about 0.15 mouth widths under the upper lip, the lower ones 0.04 over the
// lower lip (the lower lip covers most of them); in a narrow opening, less.
constexpr float kUpperTeeth = 0.15f, kUpperTeethOfGap = 0.35f;
constexpr float kLowerTeeth = 0.04f, kLowerTeethOfGap = 0.1f;

void FaceLayerBuilder::setMouthInterior(const render::Camera &camera, const fit::Appearance &appearance, unsigned appearanceGeneration,
					const Landmarks *seen, MouthInterior &out) noexcept
{
	out = MouthInterior {};
	const fit::FaceModel &m = *model_;
	const auto project = [&](std::span<const Eigen::Vector3f> positions, int landmark) {
		const Eigen::Vector3f &p = positions[m.landmarkVertices[landmark]];
		const float z = std::max(p.z(), 1e-6f);
		return Eigen::Vector2f(camera.focalPx * p.x() / z + camera.cx, camera.focalPx * p.y() / z + camera.cy);
	};
	// The inner lips corner to corner, upper then lower (iBUG 60 61 62 63 64 and 60 67 66 65 64).
	constexpr int upper[kMouthLipPoints] = { 60, 61, 62, 63, 64 }, lower[kMouthLipPoints] = { 60, 67, 66, 65, 64 };
	const auto gap = [&](std::span<const Eigen::Vector3f> positions) {
		return ((project(positions, 61) - project(positions, 67)).norm() +
			(project(positions, 62) - project(positions, 66)).norm() +
			(project(positions, 63) - project(positions, 65)).norm()) /
		       3.0f;
	};
	const std::span<const Eigen::Vector3f> target = target_.positions(), source = source_.positions();
	// Where the warp takes the inner lips. The fitted mesh's lips are where the person's learnt
	// neutral puts them, not always where the camera sees them: a smile held from the start
	// leaves the teeth showing between lips the fit has closed, and those teeth ride on the lip
	// triangles. The lips seen, moved as the mesh moves them, are the edges of the warped opening;
	// without them, the target mesh's own.
	const auto lipAt = [&](int landmark) -> Eigen::Vector2f {
		const Eigen::Vector2f own = project(target, landmark);
		if (!seen)
			return own;
		const Point2f &p = (*seen)[static_cast<std::size_t>(landmark)];
		const Eigen::Vector2f at = Eigen::Vector2f(p.x, p.y) + own - project(source, landmark);
		return at.allFinite() ? at : own;
	};
	const Eigen::Vector2f left = lipAt(60), right = lipAt(64);
	const float width = (right - left).norm();
	if (!(width > 2.0f) || !std::isfinite(width))
		return;
	out.amount = std::clamp(((gap(target) - gap(source)) / width - kInteriorStart) / kFullInterior, 0.0f, 1.0f);
	if (!(out.amount > 0.0f)) {
		out.amount = 0.0f;
		return;
	}
	out.origin = left;
	out.axis = (right - left) / width;
	const auto mouthFrame = [&](const Eigen::Vector2f &p) {
		const Eigen::Vector2f d = p - left;
		return Eigen::Vector2f(d.dot(out.axis), out.axis.x() * d.y() - out.axis.y() * d.x());
	};
	// Teeth seen between the lips that the fit closed ride on the upper lip's triangles down to
	// the mesh's own inner lip: the cavity starts below them, and they count as the upper teeth.
	// Below the mesh's lower lip, those on its triangles are covered down to the lip seen.
	float seenTeeth = 0.0f;
	for (int i = 0; i < kMouthLipPoints; ++i)
		for (auto [lip, landmarks] : { std::pair { &out.upper, upper }, std::pair { &out.lower, lower } }) {
			const Eigen::Vector2f carried = mouthFrame(lipAt(landmarks[i])), own = mouthFrame(project(target, landmarks[i]));
			(*lip)[i] = { carried.x(), std::max(carried.y(), own.y()) };
			if (lip == &out.upper && i == kMouthLipPoints / 2)
				seenTeeth = std::max(0.0f, own.y() - carried.y());
			if (i > 0) // the polyline's u must not run back
				(*lip)[i].x() = std::max((*lip)[i].x(), (*lip)[i - 1].x());
		}
	const float middle = std::max(0.0f, out.lower[2].y() - out.upper[2].y());
	out.upperTeeth = std::max(0.0f, std::min(kUpperTeeth * width, kUpperTeethOfGap * middle) - seenTeeth);
	out.lowerTeeth = std::min(kLowerTeeth * width, kLowerTeethOfGap * middle);

	// The colours follow the face's own: its mean albedo lit from the front. Texels no frame saw
	// are left near 0 by the estimate and do not count.
	if (!skinKnown_ || skinGeneration_ != appearanceGeneration) {
		Eigen::Vector3d sum = Eigen::Vector3d::Zero();
		std::size_t seen = 0;
		for (std::size_t i = 0; i + 2 < appearance.albedo.size(); i += 3) {
			const Eigen::Vector3f a(appearance.albedo[i], appearance.albedo[i + 1], appearance.albedo[i + 2]);
			if (a.sum() > 0.02f) {
				sum += a.cast<double>();
				++seen;
			}
		}
		skin_ = seen ? Eigen::Vector3f((sum / static_cast<double>(seen)).cast<float>()) : Eigen::Vector3f::Constant(0.5f);
		skinGeneration_ = appearanceGeneration;
		skinKnown_ = true;
	}
	const Eigen::Vector3f lit =
		skin_.cwiseProduct(render::shade(appearance.lighting, Eigen::Vector3f(0.0f, 0.0f, -1.0f))).cwiseMax(0.0f);
	const float luma = 0.299f * lit.x() + 0.587f * lit.y() + 0.114f * lit.z();
	// Teeth a little brighter than the skin and less saturated; the cavity a dark red of it, the
	// tongue a redder one.
	const float teeth = std::clamp(1.15f * luma + 0.15f, 0.0f, 0.95f);
	out.teeth = Eigen::Vector3f(0.88f * teeth, 0.95f * teeth, teeth);
	out.cavity = Eigen::Vector3f(0.12f * lit.z(), 0.12f * lit.y(), 0.30f * lit.x());
	out.tongue = Eigen::Vector3f(0.20f * lit.z(), 0.22f * lit.y(), 0.50f * lit.x());
}

} // namespace moodcam::composite
