// The face-api manifest import and int8 weight rounding shared by the converters.
#include "tools/convert/face_api_import.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace moodcam::convert {

// face-api manifest → float tensors under their own names.
Result<nn::ModelFile> importFaceApi(const std::string &manifestPath, const std::string &weightsPath)
{
	nlohmann::json manifest;
	try {
		std::ifstream f(manifestPath);
		if (!f)
			return notFound("cannot open '" + manifestPath + "'");
		manifest = nlohmann::json::parse(f);
	} catch (const std::exception &e) {
		return invalidArgument("'" + manifestPath + "' is not valid JSON: " + e.what());
	}
	std::ifstream wf(weightsPath, std::ios::binary);
	if (!wf)
		return notFound("cannot open '" + weightsPath + "'");
	const std::vector<unsigned char> bin { std::istreambuf_iterator<char>(wf), {} };
	nn::ModelFile model;
	std::size_t at = 0;
	try {
		for (const auto &group : manifest)
			for (const auto &w : group.at("weights")) {
				const std::string name = w.at("name");
				std::vector<int> shape = w.at("shape");
				std::size_t count = 1;
				for (int d : shape)
					count *= static_cast<std::size_t>(d);
				std::vector<float> values(count);
				if (w.contains("quantization")) {
					const auto &q = w.at("quantization");
					if (q.at("dtype") != "uint8")
						return invalidArgument("tensor '" + name + "': only uint8 quantisation is supported");
					const float scale = q.at("scale"), min = q.at("min");
					if (at + count > bin.size())
						return invalidArgument("'" + weightsPath + "' is shorter than its manifest says (at '" +
								       name + "')");
					for (std::size_t i = 0; i < count; ++i)
						values[i] = static_cast<float>(bin[at + i]) * scale + min;
					at += count;
				} else {
					if (w.at("dtype") != "float32" || at + 4 * count > bin.size())
						return invalidArgument("tensor '" + name + "': unsupported dtype or past the end of '" +
								       weightsPath + "'");
					std::memcpy(values.data(), bin.data() + at, 4 * count);
					at += 4 * count;
				}
				if (Status s = model.add(name, nn::DType::F32, shape, std::span<const float>(values)); !s)
					return s;
			}
	} catch (const nlohmann::json::exception &e) {
		return invalidArgument("'" + manifestPath + "' is not a weights manifest: " + e.what());
	}
	if (at != bin.size())
		return invalidArgument("'" + weightsPath + "' has " + std::to_string(bin.size() - at) +
				       " bytes its manifest does not describe");
	return model;
}

Quantised quantiseRows(const std::vector<float> &w, int rows, int cols)
{
	Quantised out { std::vector<std::int8_t>(w.size()), std::vector<float>(rows) };
	for (int r = 0; r < rows; ++r) {
		float m = 0.0f;
		for (int c = 0; c < cols; ++c)
			m = std::max(m, std::fabs(w[r * cols + c]));
		const float s = m > 0.0f ? m / 127.0f : 1.0f;
		out.scales[r] = s;
		for (int c = 0; c < cols; ++c)
			out.q[r * cols + c] = static_cast<std::int8_t>(std::clamp(std::lround(w[r * cols + c] / s), -127l, 127l));
	}
	return out;
}

std::vector<float> transposeToRows(const std::vector<float> &w, int inner, int cout)
{
	std::vector<float> t(w.size());
	for (int i = 0; i < inner; ++i)
		for (int o = 0; o < cout; ++o)
			t[o * inner + i] = w[i * cout + o];
	return t;
}

} // namespace moodcam::convert
