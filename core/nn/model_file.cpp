// Model file writer and the strict reader that refuses anything it cannot trust.
#include "core/nn/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace moodcam::nn {

namespace {

constexpr char kMagic[4] = { 'M', 'C', 'M', '1' };
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kEntryBytes = 96;
constexpr std::size_t kAlign = 16;
constexpr std::uint64_t kMaxPayloadBytes = std::uint64_t { 1 } << 30;

void putU32(std::vector<std::byte> &out, std::size_t at, std::uint32_t v)
{
	for (int i = 0; i < 4; ++i)
		out[at + i] = std::byte((v >> (8 * i)) & 0xff);
}

void putU64(std::vector<std::byte> &out, std::size_t at, std::uint64_t v)
{
	for (int i = 0; i < 8; ++i)
		out[at + i] = std::byte((v >> (8 * i)) & 0xff);
}

std::uint32_t getU32(std::span<const std::byte> in, std::size_t at)
{
	std::uint32_t v = 0;
	for (int i = 0; i < 4; ++i)
		v |= std::uint32_t(in[at + i]) << (8 * i);
	return v;
}

std::uint64_t getU64(std::span<const std::byte> in, std::size_t at)
{
	std::uint64_t v = 0;
	for (int i = 0; i < 8; ++i)
		v |= std::uint64_t(in[at + i]) << (8 * i);
	return v;
}

std::size_t alignUp(std::size_t n) { return (n + kAlign - 1) / kAlign * kAlign; }

Status bad(const std::string &source, const std::string &problem) { return invalidArgument("model '" + source + "': " + problem); }

} // namespace

const char *dtypeName(DType type) noexcept
{
	switch (type) {
	case DType::F32:
		return "f32";
	case DType::S8:
		return "s8";
	case DType::S32:
		return "s32";
	}
	return "unknown";
}

std::size_t dtypeBytes(DType type) noexcept
{
	switch (type) {
	case DType::F32:
	case DType::S32:
		return 4;
	case DType::S8:
		return 1;
	}
	return 0;
}

std::size_t Tensor::elementCount() const noexcept
{
	std::size_t n = 1;
	for (int d : shape)
		n *= static_cast<std::size_t>(d);
	return n;
}

std::string Tensor::shapeText() const
{
	std::string s = "[";
	for (std::size_t i = 0; i < shape.size(); ++i)
		s += (i ? ", " : "") + std::to_string(shape[i]);
	return s + "]";
}

std::uint32_t crc32(std::span<const std::byte> bytes, std::uint32_t crc) noexcept
{
	static const auto table = [] {
		std::array<std::uint32_t, 256> t {};
		for (std::uint32_t i = 0; i < 256; ++i) {
			std::uint32_t c = i;
			for (int k = 0; k < 8; ++k)
				c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
			t[i] = c;
		}
		return t;
	}();
	crc = ~crc;
	for (std::byte b : bytes)
		crc = table[(crc ^ std::uint32_t(b)) & 0xff] ^ (crc >> 8);
	return ~crc;
}

Status ModelFile::add(std::string name, DType dtype, std::vector<int> shape, std::span<const std::byte> data)
{
	if (name.empty() || name.size() >= kMaxTensorName)
		return invalidArgument("tensor name '" + name + "' must have 1 to " + std::to_string(kMaxTensorName - 1) + " characters");
	if (find(name))
		return invalidArgument("tensor '" + name + "' added twice");
	if (shape.empty() || shape.size() > kMaxTensorRank)
		return invalidArgument("tensor '" + name + "' needs rank 1 to 4");
	Tensor t { std::move(name), dtype, std::move(shape), {} };
	for (int d : t.shape)
		if (d <= 0)
			return invalidArgument("tensor '" + t.name + "' has a dimension <= 0");
	if (t.elementCount() * dtypeBytes(dtype) != data.size())
		return invalidArgument("tensor '" + t.name + "' " + t.shapeText() + " does not match its " + std::to_string(data.size()) +
				       " bytes");
	t.data.assign(data.begin(), data.end());
	tensors_.push_back(std::move(t));
	return {};
}

std::vector<std::byte> ModelFile::serialize() const
{
	const std::size_t tableBytes = tensors_.size() * kEntryBytes;
	std::size_t payload = 0;
	std::vector<std::size_t> offsets;
	for (const Tensor &t : tensors_) {
		offsets.push_back(payload);
		payload = alignUp(payload + t.data.size());
	}
	std::vector<std::byte> out(kHeaderBytes + tableBytes + payload, std::byte { 0 });
	std::memcpy(out.data(), kMagic, 4);
	putU32(out, 4, kModelFileVersion);
	putU32(out, 8, static_cast<std::uint32_t>(tensors_.size()));
	putU64(out, 16, payload);
	for (std::size_t i = 0; i < tensors_.size(); ++i) {
		const Tensor &t = tensors_[i];
		const std::size_t e = kHeaderBytes + i * kEntryBytes;
		std::memcpy(&out[e], t.name.data(), t.name.size());
		putU32(out, e + 56, static_cast<std::uint32_t>(t.dtype));
		putU32(out, e + 60, static_cast<std::uint32_t>(t.shape.size()));
		for (std::size_t d = 0; d < t.shape.size(); ++d)
			putU32(out, e + 64 + 4 * d, static_cast<std::uint32_t>(t.shape[d]));
		putU64(out, e + 80, offsets[i]);
		putU64(out, e + 88, t.data.size());
		std::memcpy(&out[kHeaderBytes + tableBytes + offsets[i]], t.data.data(), t.data.size());
	}
	putU32(out, 24, crc32(std::span(out).subspan(kHeaderBytes)));
	putU32(out, 28, crc32(std::span(out).first(28)));
	return out;
}

Status ModelFile::writeFile(const std::string &path) const
{
	const std::vector<std::byte> bytes = serialize();
	const std::string tmp = path + ".tmp";
	{
		std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
		if (!f)
			return ioError("cannot write model '" + path + "'");
		f.write(reinterpret_cast<const char *>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
		if (!f)
			return ioError("writing model '" + path + "' failed");
	}
	if (std::rename(tmp.c_str(), path.c_str()) != 0)
		return ioError("cannot move '" + tmp + "' to '" + path + "'");
	return {};
}

Result<ModelFile> ModelFile::parse(std::span<const std::byte> in, const std::string &source)
{
	if (in.size() < kHeaderBytes)
		return bad(source, "truncated: " + std::to_string(in.size()) + " bytes, shorter than the 32-byte header");
	if (std::memcmp(in.data(), kMagic, 4) != 0)
		return bad(source, "not a moodcam model (bad magic)");
	if (getU32(in, 28) != crc32(in.first(28)))
		return bad(source, "header checksum mismatch (corrupt header)");
	const std::uint32_t version = getU32(in, 4);
	if (version != kModelFileVersion)
		return bad(source,
			   "format version " + std::to_string(version) + ", this build reads version " + std::to_string(kModelFileVersion));
	const std::uint32_t count = getU32(in, 8);
	if (count == 0 || count > kMaxTensors)
		return bad(source, "tensor count " + std::to_string(count) + " is out of range 1.." + std::to_string(kMaxTensors));
	const std::uint64_t payload = getU64(in, 16);
	if (payload > kMaxPayloadBytes)
		return bad(source, "payload of " + std::to_string(payload) + " bytes is implausibly large");
	const std::uint64_t expected = kHeaderBytes + std::uint64_t { count } * kEntryBytes + payload;
	if (in.size() < expected)
		return bad(source, "truncated: " + std::to_string(in.size()) + " bytes, the header promises " + std::to_string(expected));
	if (in.size() > expected)
		return bad(source, std::to_string(in.size() - expected) + " unexpected trailing bytes");
	if (getU32(in, 24) != crc32(in.subspan(kHeaderBytes)))
		return bad(source, "checksum mismatch (corrupt or modified file)");

	ModelFile model;
	model.source_ = source;
	const std::size_t payloadAt = kHeaderBytes + std::size_t { count } * kEntryBytes;
	for (std::uint32_t i = 0; i < count; ++i) {
		const std::size_t e = kHeaderBytes + std::size_t { i } * kEntryBytes;
		const char *raw = reinterpret_cast<const char *>(&in[e]);
		const std::size_t len = std::find(raw, raw + kMaxTensorName, '\0') - raw;
		const std::string where = "tensor #" + std::to_string(i);
		if (len == 0 || len == kMaxTensorName)
			return bad(source, where + " has an empty or unterminated name");
		Tensor t;
		t.name.assign(raw, len);
		if (!std::all_of(t.name.begin(), t.name.end(), [](char c) { return c > 0x20 && c < 0x7f; }))
			return bad(source, where + " has a name with unprintable characters");
		if (model.find(t.name))
			return bad(source, "tensor '" + t.name + "' appears twice");
		const std::uint32_t dtype = getU32(in, e + 56);
		if (dtype < 1 || dtype > 3)
			return bad(source, "tensor '" + t.name + "' has unknown dtype " + std::to_string(dtype));
		t.dtype = static_cast<DType>(dtype);
		const std::uint32_t rank = getU32(in, e + 60);
		if (rank < 1 || rank > kMaxTensorRank)
			return bad(source, "tensor '" + t.name + "' has rank " + std::to_string(rank) + ", expected 1..4");
		std::uint64_t elements = 1;
		for (std::uint32_t d = 0; d < rank; ++d) {
			const std::uint32_t dim = getU32(in, e + 64 + 4 * d);
			if (dim == 0 || dim > (1u << 24))
				return bad(source, "tensor '" + t.name + "' has dimension " + std::to_string(dim));
			elements *= dim;
			if (elements > kMaxPayloadBytes)
				return bad(source, "tensor '" + t.name + "' is implausibly large");
			t.shape.push_back(static_cast<int>(dim));
		}
		const std::uint64_t offset = getU64(in, e + 80);
		const std::uint64_t bytes = getU64(in, e + 88);
		if (bytes != elements * dtypeBytes(t.dtype))
			return bad(source, "tensor '" + t.name + "' " + t.shapeText() + " " + dtypeName(t.dtype) + " declares " +
						   std::to_string(bytes) + " bytes");
		if (offset % kAlign != 0 || offset > payload || bytes > payload - offset)
			return bad(source, "tensor '" + t.name + "' lies outside the payload");
		const auto *begin = in.data() + payloadAt + offset;
		t.data.assign(begin, begin + bytes);
		model.tensors_.push_back(std::move(t));
	}
	return model;
}

Result<ModelFile> ModelFile::readFile(const std::string &path)
{
	std::ifstream f(path, std::ios::binary | std::ios::ate);
	if (!f)
		return notFound("model '" + path + "': cannot open (missing or unreadable)");
	const std::streamoff size = f.tellg();
	if (size < 0 || static_cast<std::uint64_t>(size) > kMaxPayloadBytes + (1u << 20))
		return bad(path, "cannot read its size or it is implausibly large");
	std::vector<std::byte> bytes(static_cast<std::size_t>(size));
	f.seekg(0);
	f.read(reinterpret_cast<char *>(bytes.data()), size);
	if (!f)
		return ioError("model '" + path + "': read failed");
	return parse(bytes, path);
}

const Tensor *ModelFile::find(std::string_view name) const noexcept
{
	for (const Tensor &t : tensors_)
		if (t.name == name)
			return &t;
	return nullptr;
}

Result<const Tensor *> ModelFile::expect(std::string_view name, DType dtype, const std::vector<int> &shape) const
{
	const Tensor *t = find(name);
	if (!t)
		return bad(source_, "tensor '" + std::string(name) + "' is missing");
	Tensor want { std::string(name), dtype, shape, {} };
	if (t->dtype != dtype || t->shape != shape)
		return bad(source_, "tensor '" + t->name + "' is " + dtypeName(t->dtype) + " " + t->shapeText() + ", expected " +
					    dtypeName(dtype) + " " + want.shapeText());
	return t;
}

Result<std::vector<float>> readFloats(const ModelFile &m, const std::string &name, const std::vector<int> &shape)
{
	auto t = m.expect(name, DType::F32, shape);
	if (!t)
		return t.status();
	auto v = (*t)->as<float>();
	for (float x : v)
		if (!std::isfinite(x))
			return invalidArgument("model '" + m.source() + "': tensor '" + name + "' holds a non-finite value");
	return std::vector<float>(v.begin(), v.end());
}

Result<std::vector<float>> readScales(const ModelFile &m, const std::string &name, int n)
{
	auto v = readFloats(m, name, { n });
	if (!v)
		return v;
	for (float s : *v)
		if (s <= 0.0f)
			return invalidArgument("model '" + m.source() + "': tensor '" + name + "' holds a scale <= 0");
	return v;
}

Result<std::vector<std::int8_t>> readWeightsS8(const ModelFile &m, const std::string &name, const std::vector<int> &shape)
{
	auto t = m.expect(name, DType::S8, shape);
	if (!t)
		return t.status();
	auto v = (*t)->as<std::int8_t>();
	if (std::find(v.begin(), v.end(), std::int8_t { -128 }) != v.end())
		return invalidArgument("model '" + m.source() + "': tensor '" + name + "' holds -128 (weights are symmetric, -127..127)");
	return std::vector<std::int8_t>(v.begin(), v.end());
}

} // namespace moodcam::nn
