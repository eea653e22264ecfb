// The "camera unavailable" card the box sends while its camera is gone.
#pragma once

#include "core/base/image.hpp"

namespace moodcam {

// Draws the card into a BGR888 view of any size.
void drawCameraUnavailable(const ImageView &bgr);

} // namespace moodcam
