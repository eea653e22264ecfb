// How well an expression mapping does on held-out sequences, against the paper's linear baseline
// (Eq. 7): target recognition by a separate classifier, lip sync, jitter.
#pragma once

#include "core/transform/expression_mapper.hpp"
#include "core/transform/temporal_transform.hpp"
#include "tools/train/domain_classifier.hpp"
#include "tools/train/expression_data.hpp"

#include <vector>

namespace moodcam::train {

enum class MappingMethod {
	CycleGan, // G (relayed through neutral as needed), windowed and lip-corrected (Eq. 6)
	Linear, // Eq. 7, with the same lip correction (as the paper compares it), no window
};

struct MappingScores {
	float labelledTarget = 0.0f; // fraction of output frames the classifier calls the target
	float lipErrorMm = 0.0f; // mean difference of the mouth's inner and outer openings from the tracked ones, mm
	float jitter = 0.0f; // mean squared second difference of v*, per frame (summed over shapes)
	float sourceJitter = 0.0f; // the same of the source sequence
	int frames = 0;
};

// The per-frame outputs of one sequence (v* of every frame that came out of the window).
struct MappedSequence {
	std::vector<ExpressionVector> source, mapped;
};

// Runs one source sequence through `method` to `target` (temporal.windowRadius applies to
// CycleGan only; Linear uses k = 0 as in the paper's comparison).
MappedSequence mapSequence(transform::ExpressionMapper &mapper, const transform::LipBasis &basis,
			   const transform::TemporalSettings &temporal, MappingMethod method, Expression source, Expression target,
			   const ExpressionSequence &sequence);

MappingScores scoreMapping(transform::ExpressionMapper &mapper, const transform::LipBasis &basis,
			   const transform::TemporalSettings &temporal, const DomainClassifier &classifier, MappingMethod method,
			   Expression source, Expression target, const std::vector<ExpressionSequence> &sequences);

// Mean squared second difference Σ_shapes (v_{t+1} − 2 v_t + v_{t−1})², averaged over t.
float meanSquaredSecondDifference(const std::vector<ExpressionVector> &v);

// A classifier over every domain the synthetic process models (or those in `domains`), trained
// on its own seeds (from firstSeed on), apart from any mapping's training or test data.
DomainClassifier trainDomainClassifier(const ExpressionSynth &synth, const std::vector<Expression> &domains, int sequencesPerDomain,
				       int frames, std::uint64_t firstSeed);

} // namespace moodcam::train
