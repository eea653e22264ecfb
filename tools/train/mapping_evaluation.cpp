// Held-out evaluation of the mappings: each method's frames go through the same scoring.
#include "tools/train/mapping_evaluation.hpp"

#include <cmath>

namespace moodcam::train {

float meanSquaredSecondDifference(const std::vector<ExpressionVector> &v)
{
	if (v.size() < 3)
		return 0.0f;
	double sum = 0.0;
	for (std::size_t t = 1; t + 1 < v.size(); ++t)
		sum += (v[t + 1] - 2.0f * v[t] + v[t - 1]).squaredNorm();
	return static_cast<float>(sum / static_cast<double>(v.size() - 2));
}

MappedSequence mapSequence(transform::ExpressionMapper &mapper, const transform::LipBasis &basis,
			   const transform::TemporalSettings &temporal, MappingMethod method, Expression source, Expression target,
			   const ExpressionSequence &sequence)
{
	transform::TemporalSettings settings = temporal;
	if (method == MappingMethod::Linear)
		settings.windowRadius = 0;
	transform::TemporalTransform t;
	if (Status s = t.configure(basis, settings); !s)
		return {};
	MappedSequence out;
	for (const ExpressionVector &v : sequence.frames) {
		ExpressionVector mapped, result, tracked;
		float confidence = 1.0f;
		if (method == MappingMethod::CycleGan)
			mapper.map(source, target, v, mapped, confidence);
		else
			mapper.mapLinear(source, target, v, mapped);
		if (t.push(v, mapped, confidence, result, tracked)) {
			out.source.push_back(tracked);
			out.mapped.push_back(result);
		}
	}
	return out;
}

MappingScores scoreMapping(transform::ExpressionMapper &mapper, const transform::LipBasis &basis,
			   const transform::TemporalSettings &temporal, const DomainClassifier &classifier, MappingMethod method,
			   Expression source, Expression target, const std::vector<ExpressionSequence> &sequences)
{
	transform::TemporalTransform lips;
	transform::TemporalSettings plain;
	(void)lips.configure(basis, plain);
	MappingScores s;
	double labelled = 0.0, lip = 0.0, jitter = 0.0, sourceJitter = 0.0;
	for (const ExpressionSequence &seq : sequences) {
		const MappedSequence m = mapSequence(mapper, basis, temporal, method, source, target, seq);
		for (std::size_t i = 0; i < m.mapped.size(); ++i) {
			labelled += classifier.classify(m.mapped[i]) == target;
			// What the lip term holds: how far the mouth opens (the corners may move with the target).
			for (float d : lips.openingDifference(m.mapped[i], m.source[i]))
				lip += 10.0 * std::fabs(d) / 2.0; // cm → mm
		}
		s.frames += static_cast<int>(m.mapped.size());
		jitter += meanSquaredSecondDifference(m.mapped);
		sourceJitter += meanSquaredSecondDifference(m.source);
	}
	if (s.frames > 0) {
		s.labelledTarget = static_cast<float>(labelled / s.frames);
		s.lipErrorMm = static_cast<float>(lip / s.frames);
		s.jitter = static_cast<float>(jitter / sequences.size());
		s.sourceJitter = static_cast<float>(sourceJitter / sequences.size());
	}
	return s;
}

DomainClassifier trainDomainClassifier(const ExpressionSynth &synth, const std::vector<Expression> &domains, int sequencesPerDomain,
				       int frames, std::uint64_t firstSeed)
{
	std::vector<ExpressionSequence> seqs;
	std::vector<Expression> labels;
	for (Expression d : domains)
		for (int i = 0; i < sequencesPerDomain; ++i) {
			seqs.push_back(synth.generate(d, frames, firstSeed + static_cast<std::uint64_t>(i)));
			labels.insert(labels.end(), seqs.back().frames.size(), d);
		}
	return DomainClassifier::train(stackFrames(seqs), labels);
}

} // namespace moodcam::train
