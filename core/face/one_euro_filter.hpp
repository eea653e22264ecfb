// One Euro filter (Casiez, Roussel, Vogel, CHI 2012): a low-pass whose cutoff rises with speed,
// so a still face does not jitter and a fast mouth does not lag.
//
//   α(fc, dt) = 1 / (1 + 1 / (2π fc dt))
//   dx̂ = α(dCutoff) · (x − x̂_prev) / dt + (1 − α(dCutoff)) · dx̂_prev
//   fc = minCutoff + beta · |dx̂|
//   x̂ = α(fc) · x + (1 − α(fc)) · x̂_prev
#pragma once

#include <cmath>

namespace moodcam {

struct OneEuroSettings {
	float minCutoffHz = 1.0f; // cutoff at rest: lower = steadier
	float beta = 0.5f; // cutoff gain per unit of speed (units/s): higher = less lag
	float dCutoffHz = 1.0f; // cutoff of the speed estimate
};

class OneEuroFilter
{
public:
	void reset() noexcept { primed_ = false; }

	float filter(float x, float dtS, const OneEuroSettings &s) noexcept
	{
		if (!primed_ || !(dtS > 0.0f)) {
			primed_ = true;
			x_ = x;
			dx_ = 0.0f;
			return x;
		}
		const float dx = (x - x_) / dtS;
		dx_ += alpha(s.dCutoffHz, dtS) * (dx - dx_);
		const float cutoff = s.minCutoffHz + s.beta * std::fabs(dx_);
		x_ += alpha(cutoff, dtS) * (x - x_);
		return x_;
	}

private:
	static float alpha(float cutoffHz, float dtS) noexcept
	{
		constexpr float kTwoPi = 6.28318530718f;
		return 1.0f / (1.0f + 1.0f / (kTwoPi * cutoffHz * dtS));
	}

	bool primed_ = false;
	float x_ = 0.0f;
	float dx_ = 0.0f;
};

} // namespace moodcam
