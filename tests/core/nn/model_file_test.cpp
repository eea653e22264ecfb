// The model file round-trips, and the reader refuses every damaged file with a message that
// names the file and the problem; mutated files (re-sealed so the parser is reached) never crash.
#include "core/nn/landmark_net.hpp"
#include "core/nn/model_file.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace moodcam::nn {
namespace {

ModelFile sample()
{
	ModelFile m;
	const float f[6] = { 1, 2, 3, 4, 5, 6 };
	const std::int8_t s[3] = { -1, 0, 127 };
	const std::int32_t i[1] = { 1 << 20 };
	EXPECT_TRUE(m.add("a/weights", DType::F32, { 2, 3 }, std::span<const float>(f)).isOk());
	EXPECT_TRUE(m.add("b", DType::S8, { 3 }, std::span<const std::int8_t>(s)).isOk());
	EXPECT_TRUE(m.add("c/bias", DType::S32, { 1 }, std::span<const std::int32_t>(i)).isOk());
	return m;
}

void putU32(std::vector<std::byte> &b, std::size_t at, std::uint32_t v)
{
	for (int k = 0; k < 4; ++k)
		b[at + k] = std::byte((v >> (8 * k)) & 0xff);
}

// Recomputes both checksums so a mutation reaches the structural checks.
void reseal(std::vector<std::byte> &b)
{
	if (b.size() < 32)
		return;
	putU32(b, 24, crc32(std::span(b).subspan(32)));
	putU32(b, 28, crc32(std::span(b).first(28)));
}

std::string messageOf(std::vector<std::byte> bytes)
{
	auto r = ModelFile::parse(bytes, "test.mcm");
	return r ? std::string() : r.status().message();
}

TEST(ModelFile, RoundTripsTensors)
{
	const ModelFile m = sample();
	auto r = ModelFile::parse(m.serialize(), "mem");
	ASSERT_TRUE(r) << r.status().message();
	ASSERT_EQ(r->tensors().size(), 3u);
	const Tensor *a = r->find("a/weights");
	ASSERT_NE(a, nullptr);
	EXPECT_EQ(a->shape, (std::vector<int> { 2, 3 }));
	EXPECT_EQ(a->as<float>()[5], 6.0f);
	EXPECT_EQ(r->find("b")->as<std::int8_t>()[0], -1);
	EXPECT_EQ(r->find("c/bias")->as<std::int32_t>()[0], 1 << 20);
	EXPECT_TRUE(r->expect("a/weights", DType::F32, { 2, 3 }));
	EXPECT_NE(r->expect("a/weights", DType::F32, { 3, 2 }).status().message().find("expected f32 [3, 2]"), std::string::npos);
	EXPECT_NE(r->expect("zzz", DType::F32, { 1 }).status().message().find("'zzz' is missing"), std::string::npos);
}

TEST(ModelFile, CrcMatchesTheStandardCheckValue)
{
	const char *text = "123456789";
	EXPECT_EQ(crc32(std::as_bytes(std::span(text, 9))), 0xcbf43926u);
}

TEST(ModelFile, WriterRefusesBadTensors)
{
	ModelFile m;
	const float f[2] = { 1, 2 };
	EXPECT_FALSE(m.add("", DType::F32, { 2 }, std::span<const float>(f)));
	EXPECT_FALSE(m.add(std::string(60, 'x'), DType::F32, { 2 }, std::span<const float>(f)));
	EXPECT_FALSE(m.add("x", DType::F32, { 3 }, std::span<const float>(f)));
	EXPECT_FALSE(m.add("x", DType::F32, { 0, 2 }, std::span<const float>(f)));
	EXPECT_TRUE(m.add("x", DType::F32, { 2 }, std::span<const float>(f)));
	EXPECT_FALSE(m.add("x", DType::F32, { 2 }, std::span<const float>(f)));
}

TEST(ModelFile, RefusesDamagedFilesByName)
{
	const std::vector<std::byte> good = sample().serialize();
	EXPECT_NE(messageOf({}).find("model 'test.mcm': truncated"), std::string::npos);
	EXPECT_NE(messageOf({ good.begin(), good.begin() + 40 }).find("truncated"), std::string::npos);
	EXPECT_NE(messageOf({ good.begin(), good.end() - 1 }).find("truncated"), std::string::npos);
	auto longer = good;
	longer.push_back(std::byte { 0 });
	EXPECT_NE(messageOf(longer).find("trailing"), std::string::npos);
	auto magic = good;
	magic[0] = std::byte { 'X' };
	EXPECT_NE(messageOf(magic).find("bad magic"), std::string::npos);
	auto flipped = good;
	flipped[good.size() - 3] ^= std::byte { 0x10 };
	EXPECT_NE(messageOf(flipped).find("checksum mismatch"), std::string::npos);
	auto header = good;
	header[9] ^= std::byte { 1 };
	EXPECT_NE(messageOf(header).find("header checksum"), std::string::npos);
	auto version = good;
	putU32(version, 4, 7);
	reseal(version);
	EXPECT_NE(messageOf(version).find("format version 7"), std::string::npos);
	auto dtype = good;
	putU32(dtype, 32 + 56, 9);
	reseal(dtype);
	EXPECT_NE(messageOf(dtype).find("unknown dtype 9"), std::string::npos);
	auto shape = good;
	putU32(shape, 32 + 64, 5); // [5, 3] no longer matches 24 bytes
	reseal(shape);
	EXPECT_NE(messageOf(shape).find("declares 24 bytes"), std::string::npos);
	auto dup = good;
	std::memcpy(&dup[32 + 96], "a/weights", 10);
	reseal(dup);
	EXPECT_NE(messageOf(dup).find("appears twice"), std::string::npos);
}

TEST(ModelFile, ReadFileNamesMissingFiles)
{
	auto r = ModelFile::readFile("/nonexistent/landmarks.mcm");
	ASSERT_FALSE(r);
	EXPECT_NE(r.status().message().find("'/nonexistent/landmarks.mcm'"), std::string::npos);
}

// A corpus of mutated files: bit flips, byte overwrites with boundary values, truncations and
// extensions, each re-sealed. Parsing must either succeed or explain itself; the sanitizer build
// turns any out-of-bounds read into a failure.
TEST(ModelFileFuzz, MutatedFilesNeverCrash)
{
	const std::vector<std::byte> good = sample().serialize();
	std::mt19937 rng(42);
	int refused = 0;
	for (int round = 0; round < 20000; ++round) {
		std::vector<std::byte> b = good;
		const int edits = 1 + static_cast<int>(rng() % 4);
		for (int e = 0; e < edits; ++e) {
			const std::size_t at = rng() % b.size();
			switch (rng() % 5) {
			case 0:
				b[at] ^= std::byte(1u << (rng() % 8));
				break;
			case 1: {
				static const std::uint8_t edge[] = { 0x00, 0x01, 0x7f, 0x80, 0xff };
				b[at] = std::byte(edge[rng() % 5]);
				break;
			}
			case 2:
				b.resize(at);
				break;
			case 3:
				b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), std::byte(rng() & 0xff));
				break;
			default:
				if (at + 4 <= b.size())
					putU32(b, at, static_cast<std::uint32_t>(rng()));
			}
			if (b.empty())
				break;
		}
		if (rng() % 8 != 0)
			reseal(b);
		auto r = ModelFile::parse(b, "fuzz.mcm");
		if (!r) {
			++refused;
			ASSERT_EQ(r.status().message().rfind("model 'fuzz.mcm': ", 0), 0u) << r.status().message();
		}
	}
	EXPECT_GT(refused, 15000);
}

#ifdef MOODCAM_MODEL_DIR
// The real model, mutated in its quantised tensors' bytes and re-sealed: loading the network
// either succeeds (a value changed within range) or names the problem.
TEST(ModelFileFuzz, MutatedLandmarkModelsLoadOrExplain)
{
	const std::string path = MOODCAM_MODEL_DIR "/landmarks.mcm";
	if (!std::filesystem::exists(path))
		GTEST_SKIP() << "no converted model at " << path << " (the native build makes it)";
	std::ifstream f(path, std::ios::binary);
	std::vector<char> raw { std::istreambuf_iterator<char>(f), {} };
	std::vector<std::byte> good(raw.size());
	std::memcpy(good.data(), raw.data(), raw.size());
	std::mt19937 rng(7);
	int loaded = 0, refused = 0;
	for (int round = 0; round < 150; ++round) {
		std::vector<std::byte> b = good;
		const std::size_t at = rng() % b.size();
		b[at] = std::byte(rng() & 0xff);
		if (round % 3 == 0)
			putU32(b, 32 + (rng() % 150) * 96 + 60 + 4 * (rng() % 6), static_cast<std::uint32_t>(rng() % 300));
		reseal(b);
		auto m = ModelFile::parse(b, "fuzz.mcm");
		if (!m) {
			++refused;
			continue;
		}
		auto net = LandmarkNetS8::load(*m, referenceKernels());
		auto fnet = LandmarkNetF32::load(*m);
		(net ? loaded : refused) += 1;
		if (!net) {
			EXPECT_EQ(net.status().message().rfind("model 'fuzz.mcm': ", 0), 0u) << net.status().message();
		}
		(void)fnet;
	}
	// Both outcomes occur: changed weight bytes load, broken shapes and scales are refused.
	EXPECT_GT(loaded, 0);
	EXPECT_GT(refused, 0);
}
#endif

} // namespace
} // namespace moodcam::nn
