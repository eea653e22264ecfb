// The CPU drawing of the face, mouth and eye layers (steps 1–3 of compositor.hpp) into a float buffer.
#pragma once

#include "core/composite/compositor.hpp"
#include "core/render/rasterizer.hpp"

#include <span>
#include <vector>

namespace moodcam::composite {

class CpuLayers
{
public:
	// Buffers for regions up to the frame's size; allocates.
	[[nodiscard]] Status configure(const CompositorSettings &settings);

	// Draws layers.region of the composition's layers: per region pixel (row-major,
	// region.width × region.height) four floats B, G, R, M: BGR = D = (C − S) / 255 and M the
	// mask, 0 or 1. frame: the Bgr888 source. No heap.
	void draw(const FaceLayers &layers, const ImageView &frame) noexcept;

	const float *data() const noexcept { return layers_.data(); } // region.width × region.height × 4
	const render::GBuffer &gbuffer() const noexcept { return gbuffer_; } // of the last region

private:
	// Step 2 for layers.holes[hole] (0: the mouth, with step 2b); camera is the region's.
	void drawFan(const FaceLayers &layers, int hole, const render::Camera &camera, const ImageView &frame) noexcept;

	CompositorSettings settings_;
	render::Rasterizer rasterizer_;
	render::GBuffer gbuffer_;
	std::vector<float> layers_;
};

} // namespace moodcam::composite
