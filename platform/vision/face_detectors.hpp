// Opens the face detector a file names: the CNN (a .mcm model) or an OpenCV cascade (.xml).
#pragma once

#include "core/base/status.hpp"
#include "core/face/face_detector.hpp"

#include <memory>
#include <string>

namespace moodcam {

// What the detector is searching: frames of a call (faces a quarter of the picture and up), or
// photos (faces of any size). Only the cascade searches differently; the CNN finds faces from an
// eighth of the frame height either way.
enum class DetectorUse { Call, Photo };

// A missing, damaged or unknown file is an error naming the file and the problem.
Result<std::unique_ptr<FaceDetector>> openFaceDetector(const std::string &path, DetectorUse use = DetectorUse::Call);

} // namespace moodcam
