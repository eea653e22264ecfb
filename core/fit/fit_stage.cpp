// The fit stage.
#include "core/fit/fit_stage.hpp"

#include <cmath>

namespace moodcam::fit {

FitStage::FitStage(std::unique_ptr<FaceModel> model, const FitStageSettings &settings) : model_(std::move(model)), settings_(settings) {}

FitStage::~FitStage()
{
	if (settings_.worker)
		settings_.worker->wait(); // the job uses this stage's estimator
}

Status FitStage::configure(const PipelineSettings &settings)
{
	if (!model_)
		return invalidArgument("fit: no face model");
	if (!(std::isfinite(settings.fps) && settings.fps > 0.0))
		return invalidArgument("fit: frame rate " + std::to_string(settings.fps) + " must be positive");
	if (settings_.appearanceFrames < 1 || settings_.appearanceFrames > settings_.appearance.maxFrames || settings_.appearanceEvery < 1)
		return invalidArgument("fit: appearance frames must be 1.." + std::to_string(settings_.appearance.maxFrames) +
				       " taken at least 1 frame apart");
	if (settings_.worker)
		settings_.worker->wait();
	solving_ = false;
	solved_.reset();
	width_ = settings.width;
	height_ = settings.height;
	if (Status s = fitter_.configure(*model_, settings_.fit, width_, height_); !s)
		return s;
	if (Status s = posed_.configure(*model_); !s)
		return s;
	if (Status s = rasterizer_.configure(width_, height_); !s)
		return s.withContext("fit");
	gbuffer_.resize(width_, height_);
	if (Status s = estimator_.configure(settings_.appearance); !s)
		return s.withContext("fit");
	appearance_ = Appearance {};
	forgetFrames_ = std::max(1, static_cast<int>(std::lround(settings_.forgetAfterS * settings.fps)));
	lostFrames_ = 0;
	sinceSample_ = 0;
	wasCalibrated_ = false;
	fits_ = calibrations_ = appearances_ = 0;
	return {};
}

void FitStage::process(FrameContext &ctx) noexcept
{
	if (solving_)
		takeSolved();
	ctx.identity = &fitter_.identity();
	ctx.neutralOffsets = &fitter_.neutralOffsets();
	ctx.appearance = appearance_.valid ? &appearance_ : nullptr;
	if (!ctx.frame || !ctx.face.found) {
		ctx.fit.valid = false;
		if (++lostFrames_ == forgetFrames_) {
			fitter_.reset();
			if (!solving_) // the worker's estimator: it is reset when its result is taken
				estimator_.reset();
			appearance_.valid = false;
			wasCalibrated_ = false;
			++generation_;
		}
		return;
	}
	lostFrames_ = 0;
	if (!fitter_.fit(ctx.face.landmarks, ctx.fit))
		return;
	fits_.fetch_add(1, std::memory_order_relaxed);
	if (fitter_.calibrated() && !wasCalibrated_) {
		wasCalibrated_ = true;
		calibrations_.fetch_add(1, std::memory_order_relaxed);
	}
	if (fitter_.calibrated() && !appearance_.valid && !solving_)
		collectAppearance(ctx);
	ctx.appearance = appearance_.valid ? &appearance_ : nullptr;
}

void FitStage::collectAppearance(FrameContext &ctx) noexcept
{
	const ImageView &image = ctx.frame->image;
	if (image.format != PixelFormat::Bgr888 || image.width != width_ || image.height != height_)
		return;
	if (sinceSample_++ % settings_.appearanceEvery != 0)
		return;
	posed_.pose(fitter_.identity(), ctx.fit.expression, ctx.fit, &fitter_.neutralOffsets());
	rasterizer_.rasterize(posed_.view(), PosedFace::camera(ctx.fit, width_, height_), gbuffer_);
	if (!estimator_.addFrame(image, gbuffer_))
		return;
	if (estimator_.frames() < settings_.appearanceFrames)
		return;
	if (settings_.worker) {
		solvingGeneration_ = generation_;
		solving_ = settings_.worker->post(&FitStage::solveJob, this);
		if (solving_)
			return;
	}
	if (auto solved = estimator_.solve(); solved) {
		appearance_ = std::move(*solved);
		appearances_.fetch_add(1, std::memory_order_relaxed);
	}
	estimator_.reset();
}

void FitStage::solveJob(void *stage) noexcept
{
	auto *self = static_cast<FitStage *>(stage);
	try {
		auto solved = self->estimator_.solve();
		if (solved)
			self->solved_.emplace(std::move(*solved));
	} catch (...) { // out of memory: no appearance this time; the next person tries again
		self->solved_.reset();
	}
}

void FitStage::takeSolved() noexcept
{
	if (settings_.worker->busy())
		return;
	solving_ = false;
	if (solved_ && solvingGeneration_ == generation_) {
		appearance_ = std::move(*solved_);
		appearances_.fetch_add(1, std::memory_order_relaxed);
	}
	solved_.reset();
	estimator_.reset();
}

int FitStage::counters(StageCounter *out, int max) const noexcept
{
	const StageCounter all[] = { { "fits", fits_.load(std::memory_order_relaxed) },
				     { "calibrations", calibrations_.load(std::memory_order_relaxed) },
				     { "appearances", appearances_.load(std::memory_order_relaxed) } };
	int n = 0;
	for (; n < max && n < 3; ++n)
		out[n] = all[n];
	return n;
}

} // namespace moodcam::fit
