// The box's own model format: named tensors with shapes, one versioned, checksummed file.
//
// Layout (little endian):
//   header  (32 bytes)  magic "MCM1", u32 version, u32 tensorCount, u32 reserved(0),
//                       u64 payloadBytes, u32 crc32 of everything after the header, u32 headerCrc32
//                       (CRC-32 of the first 28 header bytes)
//   table   tensorCount × 96 bytes: char name[56] (NUL padded), u32 dtype, u32 rank, u32 dims[4],
//                       u64 offset (into the payload, 16-byte aligned), u64 bytes
//   payload payloadBytes bytes of tensor data
// A reader checks every field before it trusts it; a file that fails any check is refused with a
// message that names the file and the problem.
#pragma once

#include "core/base/status.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace moodcam::nn {

inline constexpr std::uint32_t kModelFileVersion = 1;
inline constexpr std::size_t kMaxTensorName = 56;
inline constexpr int kMaxTensorRank = 4;
inline constexpr std::uint32_t kMaxTensors = 4096;

enum class DType : std::uint32_t {
	F32 = 1,
	S8 = 2,
	S32 = 3,
};

const char *dtypeName(DType type) noexcept;
std::size_t dtypeBytes(DType type) noexcept;

struct Tensor {
	std::string name;
	DType dtype = DType::F32;
	std::vector<int> shape;
	std::vector<std::byte> data;

	std::size_t elementCount() const noexcept;
	std::string shapeText() const;
	template <typename T> std::span<const T> as() const noexcept
	{
		return { reinterpret_cast<const T *>(data.data()), data.size() / sizeof(T) };
	}
};

// CRC-32 (IEEE 802.3, reflected, as zlib computes it).
std::uint32_t crc32(std::span<const std::byte> bytes, std::uint32_t crc = 0) noexcept;

class ModelFile
{
public:
	// Adds a tensor (converter side). Names must be unique and shorter than kMaxTensorName.
	Status add(std::string name, DType dtype, std::vector<int> shape, std::span<const std::byte> data);
	template <typename T> Status add(std::string name, DType dtype, std::vector<int> shape, std::span<const T> values)
	{
		return add(std::move(name), dtype, std::move(shape), std::as_bytes(values));
	}

	std::vector<std::byte> serialize() const;
	Status writeFile(const std::string &path) const;

	// Parses a whole file's bytes; `source` names it in messages.
	static Result<ModelFile> parse(std::span<const std::byte> bytes, const std::string &source);
	static Result<ModelFile> readFile(const std::string &path);

	const std::vector<Tensor> &tensors() const noexcept { return tensors_; }
	const Tensor *find(std::string_view name) const noexcept;
	// The tensor called `name` with exactly this dtype and shape, or an error naming what differs.
	Result<const Tensor *> expect(std::string_view name, DType dtype, const std::vector<int> &shape) const;
	const std::string &source() const noexcept { return source_; }

private:
	std::vector<Tensor> tensors_;
	std::string source_;
};

// Typed reads that check what a loader relies on, with messages naming the file and the tensor.
// F32 of exactly `shape`, every value finite.
Result<std::vector<float>> readFloats(const ModelFile &m, const std::string &name, const std::vector<int> &shape);
// F32 [n] of positive finite scales.
Result<std::vector<float>> readScales(const ModelFile &m, const std::string &name, int n);
// S8 of exactly `shape`, symmetric (no -128).
Result<std::vector<std::int8_t>> readWeightsS8(const ModelFile &m, const std::string &name, const std::vector<int> &shape);

} // namespace moodcam::nn
