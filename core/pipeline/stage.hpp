// One step of the per-frame pipeline (detect, landmarks, fit, map, composite, ...).
#pragma once

#include "core/base/expression.hpp"
#include "core/base/frame_pool.hpp"
#include "core/base/status.hpp"
#include "core/face/face_types.hpp"
#include "core/fit/appearance.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/transform/transform_result.hpp"

#include <cstdint>

namespace moodcam {

// What a stage may know before the first frame.
struct PipelineSettings {
	int width = 0;
	int height = 0;
	PixelFormat format = PixelFormat::Bgr888;
	double fps = 30.0;
	Expression target = Expression::Neutral;
	float intensity = 1.0f;
};

// Why the frame that goes out is what it is (the trace's `reason`).
enum class OutputReason : unsigned char {
	Off, // no composite stage (a model is missing): every frame goes out as captured
	Composited, // changed (fading in or out included)
	NoFace, // no face in that frame
	NoFit, // a face, but the 3D fit rejected it
	Calibrating, // the person is being learnt (identity, appearance)
	Doubted, // the tracker doubts the face: faded out
	Passthrough, // the button's passthrough: faded out
	Late, // the stages before compositing ran past the frame's budget
	Failed, // the compositor refused the frame
	LastFrame, // the last frame of a file, held back by the delay, goes out as captured
};
const char *outputReasonName(OutputReason reason) noexcept;

// The per-frame state that stages read and fill in. The frame's pixels are edited in place;
// later stages add their results (box, landmarks, fit, ...) here as fixed-size members.
struct FrameContext {
	Frame *frame = nullptr; // the frame just captured
	// With a stage that delays (delayFrames() > 0): the frame that many frames back, which goes out
	// after this pass; null until the pipeline has filled. Stages before the delaying one only
	// read ctx.frame, so this one still holds its captured pixels when the delaying stage edits it.
	Frame *delayed = nullptr;
	bool effectApplied = false; // false: the frame that goes out is the original
	OutputReason outputReason = OutputReason::Off; // of the frame that goes out after this pass
	std::int64_t elapsedNs = 0; // time spent on this frame by the stages before the running one
	FaceResult face; // the "landmarks" stage's result
	fit::FitResult fit; // the "fit" stage's: pose, camera, expression of the face
	const fit::IdentityVector *identity = nullptr; // the person being fitted (set by "fit")
	const fit::LandmarkOffsets *neutralOffsets = nullptr; // and their learnt neutral
	const fit::Appearance *appearance = nullptr; // albedo and lighting, once estimated
	transform::TransformResult transform; // the "transform" stage's: v* of a frame (see delayFrames)
};

// A stage's own count for stats and health ("faces": 140).
struct StageCounter {
	const char *name = "";
	std::int64_t value = 0;
};

class Stage
{
public:
	virtual ~Stage() = default;
	// Short lower-case name used in stats and logs ("landmarks").
	virtual const char *name() const noexcept = 0;
	// May allocate and fail; checks everything process() relies on.
	virtual Status configure(const PipelineSettings &settings) = 0;
	// No heap, no locks, no syscalls, bounded loops.
	virtual void process(FrameContext &ctx) noexcept = 0;
	// Frames this stage holds back: it edits ctx.delayed rather than ctx.frame (0 or 1).
	virtual int delayFrames() const noexcept { return 0; }
	// Writes up to max counters; read from another thread, so values are snapshots.
	virtual int counters(StageCounter *out, int max) const noexcept
	{
		(void)out, (void)max;
		return 0;
	}
};

} // namespace moodcam
