// moodcam --trace: one CSV row per frame that goes out — what each stage decided about it.
#pragma once

#include "core/base/status.hpp"
#include "firmware/frame_loop.hpp"
#include "platform/file/output_file.hpp"

#include <array>
#include <cstdio>
#include <string>

namespace moodcam {

// Columns: frame, time_s, then moodcam-track's (face, yaw_deg, pitch_deg, roll_deg, tx_cm, ty_cm,
// tz_cm, focal_px, one per expression shape — the tracked v), then confidence, detection
// (detected / tracked / none), one mapped_<shape> per shape (v* after Eq. 6, empty when there is
// none), output (composited / original) and reason (OutputReason's names).
//
// With a stage that delays (the composite), the frame that goes out after pass n is frame n − 1:
// its row joins what the front stages found in pass n − 1 with v* and the verdict of pass n.
// Rows are formatted into a buffer the writer owns; the file is written when it fills.
class TraceWriter final : public FrameObserver
{
public:
	~TraceWriter() override;
	// shapeNames: the expression shapes in the model's order (empty without a face model: no v columns).
	[[nodiscard]] Status open(const std::string &path, const std::array<std::string, fit::kNumExpressions> *shapeNames, bool delayed,
				  double fps);
	void onFrame(const FrameContext &ctx, std::int64_t nowNs) noexcept override;
	// The last held-back frame goes out as captured: its row, then the file is closed and put in
	// place of the one at the path.
	Status close() { return finish(true); }
	// After a failed run: a trace that was at the path before stays as it was.
	Status closeAfterFailure() { return finish(false); }

private:
	struct Front {
		bool valid = false;
		std::uint64_t sequence = 0;
		FaceResult face;
		fit::FitResult fit;
	};
	Status finish(bool replace);
	void row(const Front &front, const transform::TransformResult *mapped, bool composited, OutputReason reason) noexcept;

	OutputFile out_;
	std::FILE *file_ = nullptr;
	std::string path_;
	bool shapes_ = false;
	bool delayed_ = false;
	double fps_ = 30.0;
	Front held_;
	std::int64_t rows_ = 0;
};

} // namespace moodcam
