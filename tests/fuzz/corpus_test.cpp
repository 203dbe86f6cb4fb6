// Replays each fuzz target's kept inputs (tests/fuzz/corpus/<target>/, README.md there) through the entry
// point the fuzzer ran: every input must load or fail with a message, never crash. seed_* inputs must load;
// bad_* inputs must be refused; crash_* inputs (what the fuzzer found, kept after the fix) may do either.
// Then a short fuzzing run of every target in the suite (so in CI, under the sanitizers too): each seed input
// mutated by a seeded generator (bytes flipped, replaced, inserted, removed, the input cut short or a block
// repeated, as libFuzzer's simplest mutators do), every mutant fed to the entry point, which must return.
#include "tests/fuzz/targets.hpp"

#include "engine/network_plan.hpp"
#include "engine/onnx.hpp"
#include "face/networks.hpp"
#include "stream/raw_packet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

namespace vkface::fuzz {
namespace {

std::vector<std::uint8_t> readBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// One to four mutations of `input`, drawn from `rng`.
std::vector<std::uint8_t> mutate(std::vector<std::uint8_t> input, std::mt19937& rng) {
    const int count = 1 + static_cast<int>(rng() % 4);
    for (int m = 0; m < count; ++m) {
        const std::size_t size = input.size();
        const std::size_t at = size ? rng() % size : 0;
        switch (rng() % 6) {
        case 0:
            if (size) {
                input[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
            }
            break;
        case 1: // a byte that parsers treat specially
            if (size) {
                static constexpr std::uint8_t special[] = {0, 0xff, 0x7f, 0x80, ',', '\n', '"', '{', '-', '9'};
                input[at] = special[rng() % std::size(special)];
            }
            break;
        case 2:
            input.insert(input.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng()));
            break;
        case 3:
            if (size) {
                input.erase(input.begin() + static_cast<std::ptrdiff_t>(at));
            }
            break;
        case 4:
            input.resize(at);
            break;
        default: // a block repeated in place
            if (size) {
                const std::size_t length = std::min<std::size_t>(1 + rng() % 64, size - at);
                const std::vector<std::uint8_t> block(input.begin() + static_cast<std::ptrdiff_t>(at),
                                                      input.begin() + static_cast<std::ptrdiff_t>(at + length));
                input.insert(input.begin() + static_cast<std::ptrdiff_t>(at), block.begin(), block.end());
            }
            break;
        }
    }
    return input;
}

// `mutants` mutants of `seeds`, the same ones every run (the generator's seed is fixed), each fed to `entry`,
// which says whether it loaded.
template <typename Entry>
void shortFuzzRun(const std::string& target, const std::vector<std::vector<std::uint8_t>>& seeds, Entry entry,
                  int mutants) {
    ASSERT_FALSE(seeds.empty()) << target;
    std::mt19937 rng(20261224);
    int loaded = 0;
    for (int i = 0; i < mutants; ++i) {
        const std::vector<std::uint8_t> mutant = mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
        loaded += entry(Bytes(mutant)) ? 1 : 0;
    }
    // Some mutants must still load (a mutation in a value, not in the structure), or the run only tested the
    // readers' first check; and some must not, or the mutations changed nothing.
    EXPECT_GT(loaded, 0) << "no mutant of " << target << "'s seeds loaded";
    EXPECT_LT(loaded, mutants) << "every mutant of " << target << "'s seeds loaded";
}

// The seed inputs of a corpus folder.
std::vector<std::vector<std::uint8_t>> corpusSeeds(const std::string& target) {
    std::vector<std::vector<std::uint8_t>> seeds;
    for (const auto& item : std::filesystem::directory_iterator(std::filesystem::path("tests/fuzz/corpus") / target)) {
        if (item.path().filename().string().starts_with("seed_")) {
            seeds.push_back(readBytes(item.path()));
        }
    }
    return seeds;
}

void shortFuzzRun(const std::string& target, bool (*entry)(Bytes), int mutants) {
    shortFuzzRun(target, corpusSeeds(target), entry, mutants);
}

void replayCorpus(const std::string& target, bool (*entry)(Bytes)) {
    const std::filesystem::path corpus = std::filesystem::path("tests/fuzz/corpus") / target;
    ASSERT_TRUE(std::filesystem::is_directory(corpus)) << corpus;
    int seeds = 0, files = 0;
    for (const auto& item : std::filesystem::directory_iterator(corpus)) {
        const std::string name = item.path().filename().string();
        if (name == "README.md") {
            continue;
        }
        const std::vector<std::uint8_t> bytes = readBytes(item.path());
        SCOPED_TRACE(item.path().string());
        const bool loaded = entry(bytes);
        ++files;
        if (name.starts_with("seed_")) {
            EXPECT_TRUE(loaded) << name << " must load";
            ++seeds;
        } else if (name.starts_with("bad_")) {
            EXPECT_FALSE(loaded) << name << " must be refused";
        }
    }
    EXPECT_GT(seeds, 0) << "a corpus needs a valid seed";
    EXPECT_GT(files, seeds) << "a corpus needs inputs that are refused too";
}

TEST(FuzzCorpus, GltfAvatarsLoadOrFailCleanly) {
    replayCorpus("gltf", &loadGltf);
}
TEST(FuzzCorpus, WeightCsvFilesLoadOrFailCleanly) {
    replayCorpus("weight_csv", &loadWeightCsv);
}
TEST(FuzzCorpus, AudioFilesLoadOrFailCleanly) {
    replayCorpus("audio", &loadAudio);
}
TEST(FuzzCorpus, SessionsReplayOrFailCleanly) {
    replayCorpus("session", &loadSession);
}
TEST(FuzzCorpus, DatasetsOpenOrFailCleanly) {
    replayCorpus("dataset", &loadDataset);
}

TEST(FuzzShortRun, GltfAvatars) {
    shortFuzzRun("gltf", &loadGltf, 300);
}
TEST(FuzzShortRun, WeightCsvFiles) {
    shortFuzzRun("weight_csv", &loadWeightCsv, 300);
}
TEST(FuzzShortRun, AudioFiles) {
    shortFuzzRun("audio", &loadAudio, 300);
}
TEST(FuzzShortRun, Sessions) {
    shortFuzzRun("session", &loadSession, 200);
}
TEST(FuzzShortRun, Datasets) {
    shortFuzzRun("dataset", &loadDataset, 200);
}
// The ONNX importer (what onnx_fuzz runs, without the device): a small network's model, mutated; whatever
// imports must validate or fail with a message, and plan or fail with one.
TEST(FuzzShortRun, OnnxModels) {
    std::vector<std::vector<std::uint8_t>> seeds;
    for (face::NetworkKind kind : {face::NetworkKind::MouthExpression, face::NetworkKind::Neutral}) {
        const Result<graph::Graph> g = face::buildNetwork(kind, face::smallConfig(), 3);
        ASSERT_TRUE(g.ok());
        const Result<std::vector<std::byte>> bytes = exportOnnx(*g);
        ASSERT_TRUE(bytes.ok());
        const auto* data = reinterpret_cast<const std::uint8_t*>(bytes->data());
        seeds.emplace_back(data, data + bytes->size());
    }
    shortFuzzRun(
        "onnx", seeds,
        [](Bytes data) {
            Result<graph::Graph> imported = importOnnx(std::as_bytes(data));
            if (!imported) {
                EXPECT_FALSE(imported.error().message.empty());
                return false;
            }
            if (Result<void> valid = imported->validate(); !valid) {
                EXPECT_FALSE(valid.error().message.empty());
                return false;
            }
            const Result<plan::Plan> planned = plan::planNetwork(*imported, 1);
            EXPECT_TRUE(planned.ok() || !planned.error().message.empty());
            return planned.ok();
        },
        300);
}
// The raw weights packet's decoder (what raw_packet_fuzz runs): a valid packet, mutated; an accepted packet
// must hold a finite time and weights in [0, 1].
TEST(FuzzShortRun, RawPackets) {
    stream::RawFrame frame;
    frame.senderId = 7;
    frame.sequence = 42;
    frame.time = 1.25;
    for (std::size_t i = 0; i < frame.weights.size(); ++i) {
        frame.weights[i] = static_cast<float>(i % 5) / 4.0f;
    }
    const stream::RawPacket packet = stream::encodeRawPacket(frame);
    shortFuzzRun(
        "raw packet", {std::vector<std::uint8_t>(packet.begin(), packet.end())},
        [](Bytes data) {
            const auto decoded = stream::decodeRawPacket(data);
            const stream::RawFrame* f = std::get_if<stream::RawFrame>(&decoded);
            if (f) {
                EXPECT_TRUE(std::isfinite(f->time));
                for (float w : f->weights) {
                    EXPECT_TRUE(w >= 0.0f && w <= 1.0f);
                }
            }
            return f != nullptr;
        },
        300);
}

} // namespace
} // namespace vkface::fuzz
