// The CPU reference compositor: the layers of core/composite/cpu_layers and the Laplacian pyramid
// blend of compositor.hpp (platform/vision/laplacian_blend.hpp, OpenCV's resize for the levels).
#pragma once

#include "core/composite/compositor.hpp"

#include <memory>

namespace moodcam::composite {

std::unique_ptr<Compositor> makeCpuCompositor();

} // namespace moodcam::composite
