// The detector behind a file name: .mcm → CnnFaceDetector, .xml → CascadeFaceDetector.
#include "platform/vision/face_detectors.hpp"

#include "core/face/cnn_face_detector.hpp"
#include "platform/vision/cascade_face_detector.hpp"

namespace moodcam {

namespace {
bool endsWith(const std::string &s, const char *suffix)
{
	const std::string t(suffix);
	return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}
} // namespace

Result<std::unique_ptr<FaceDetector>> openFaceDetector(const std::string &path, DetectorUse use)
{
	if (endsWith(path, ".mcm")) {
		auto d = CnnFaceDetector::open(path);
		if (!d)
			return d.status();
		return std::unique_ptr<FaceDetector>(std::move(*d));
	}
	if (endsWith(path, ".xml")) {
		auto d = use == DetectorUse::Photo ? CascadeFaceDetector::open(path, CascadeSettings { 0.03f, 0.3f, 1.1, 4 })
						   : CascadeFaceDetector::open(path);
		if (!d)
			return d.status();
		return std::unique_ptr<FaceDetector>(std::move(*d));
	}
	return invalidArgument("face detector '" + path + "': unknown kind (a .mcm model or an OpenCV .xml cascade)");
}

} // namespace moodcam
