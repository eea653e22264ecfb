// Spreading the landmarks' offsets over the mesh by surface distance.
#include "core/fit/landmark_spread.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace moodcam::fit {

Status LandmarkSpread::configure(const FaceModel &model, float full, float reach)
{
	if (!(full >= 0.0f && reach > full))
		return invalidArgument("landmark spread: the full weight's distance " + std::to_string(full) +
				       " cm must be below the reach " + std::to_string(reach) + " cm");
	MOODCAM_TRY(model.validate());
	const auto n = static_cast<std::size_t>(model.vertexCount);
	std::vector<std::vector<std::pair<int, float>>> edges(n);
	for (const render::Triangle &t : model.triangles)
		for (int k = 0; k < 3; ++k) {
			const int a = t[k], b = t[(k + 1) % 3];
			const float d = (model.neutral[static_cast<std::size_t>(a)] - model.neutral[static_cast<std::size_t>(b)]).norm();
			edges[static_cast<std::size_t>(a)].emplace_back(b, d);
			edges[static_cast<std::size_t>(b)].emplace_back(a, d);
		}
	// Per vertex, the nearest landmarks found so far (distance, landmark), nearest first.
	constexpr float kFar = std::numeric_limits<float>::infinity();
	std::vector<std::array<std::pair<float, int>, kNearest>> nearest(n);
	for (auto &v : nearest)
		v.fill({ kFar, -1 });
	std::vector<float> distance(n, kFar);
	std::vector<int> touched;
	using Item = std::pair<float, int>;
	for (int l = kFirst; l <= kLast; ++l) {
		// Dijkstra from the landmark's vertex, out to the reach.
		std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
		const int start = model.landmarkVertices[static_cast<std::size_t>(l)];
		distance[static_cast<std::size_t>(start)] = 0.0f;
		touched.push_back(start);
		queue.emplace(0.0f, start);
		while (!queue.empty()) {
			const auto [d, v] = queue.top();
			queue.pop();
			if (d > distance[static_cast<std::size_t>(v)])
				continue;
			auto &best = nearest[static_cast<std::size_t>(v)];
			if (d < best.back().first) {
				best.back() = { d, l };
				std::sort(best.begin(), best.end());
			}
			for (const auto &[w, length] : edges[static_cast<std::size_t>(v)]) {
				const float e = d + length;
				if (e < reach && e < distance[static_cast<std::size_t>(w)]) {
					if (distance[static_cast<std::size_t>(w)] == kFar)
						touched.push_back(w);
					distance[static_cast<std::size_t>(w)] = e;
					queue.emplace(e, w);
				}
			}
		}
		for (int v : touched)
			distance[static_cast<std::size_t>(v)] = kFar;
		touched.clear();
	}
	vertices_.clear();
	near_.clear();
	for (std::size_t v = 0; v < n; ++v) {
		const auto &best = nearest[v];
		if (best[0].second < 0)
			continue;
		const float d0 = best[0].first;
		const float t = std::clamp((reach - d0) / (reach - full), 0.0f, 1.0f);
		const float fade = t * t * (3.0f - 2.0f * t);
		Near entry;
		if (d0 <= 1e-6f) { // the landmark's own vertex
			entry.landmark[0] = best[0].second;
			entry.weight[0] = fade;
		} else {
			float sum = 0.0f;
			for (int k = 0; k < kNearest; ++k)
				if (best[static_cast<std::size_t>(k)].second >= 0)
					sum += 1.0f / (best[static_cast<std::size_t>(k)].first * best[static_cast<std::size_t>(k)].first);
			for (int k = 0; k < kNearest; ++k) {
				const auto &[d, l] = best[static_cast<std::size_t>(k)];
				entry.landmark[static_cast<std::size_t>(k)] = l < 0 ? 0 : l;
				entry.weight[static_cast<std::size_t>(k)] = l < 0 ? 0.0f : fade / (d * d * sum);
			}
		}
		vertices_.push_back(static_cast<int>(v));
		near_.push_back(entry);
	}
	return Status::ok();
}

void LandmarkSpread::add(const LandmarkOffsets &offsets, std::span<Eigen::Vector3f> out) const noexcept
{
	for (std::size_t i = 0; i < vertices_.size(); ++i) {
		const Near &e = near_[i];
		Eigen::Vector3f sum = Eigen::Vector3f::Zero();
		for (int k = 0; k < kNearest; ++k)
			sum += e.weight[static_cast<std::size_t>(k)] *
			       offsets[static_cast<std::size_t>(e.landmark[static_cast<std::size_t>(k)])];
		out[static_cast<std::size_t>(vertices_[i])] += sum;
	}
}

} // namespace moodcam::fit
