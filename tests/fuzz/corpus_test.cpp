// Replays each fuzz target's kept inputs (tests/fuzz/corpus/<target>/, README.md there) through the entry
// point the fuzzer ran: every input must load or fail with a message, never crash. seed_* inputs must load;
// bad_* inputs must be refused; crash_* inputs (what the fuzzer found, kept after the fix) may do either.
// Then a short fuzzing run of every target in the suite (so in CI, under the sanitizers too): each seed input
// mutated by a seeded generator (bytes flipped, replaced, inserted, removed, the input cut short or a block
// repeated, as libFuzzer's simplest mutators do), every mutant fed to the entry point, which must return.
#include "tests/fuzz/targets.hpp"

#include <gtest/gtest.h>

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

// `mutants` mutants of the target's seed inputs, the same ones every run (the generator's seed is fixed).
void shortFuzzRun(const std::string& target, bool (*entry)(Bytes), int mutants) {
    const std::filesystem::path corpus = std::filesystem::path("tests/fuzz/corpus") / target;
    std::vector<std::vector<std::uint8_t>> seeds;
    for (const auto& item : std::filesystem::directory_iterator(corpus)) {
        if (item.path().filename().string().starts_with("seed_")) {
            seeds.push_back(readBytes(item.path()));
        }
    }
    ASSERT_FALSE(seeds.empty()) << corpus;
    std::mt19937 rng(20261224);
    int loaded = 0;
    for (int i = 0; i < mutants; ++i) {
        const std::vector<std::uint8_t> mutant = mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
        loaded += entry(mutant) ? 1 : 0;
    }
    // Some mutants must still load (a mutation in a value, not in the structure), or the run only tested the
    // readers' first check.
    EXPECT_GT(loaded, 0) << "no mutant of " << target << "'s seeds loaded";
    EXPECT_LT(loaded, mutants) << "every mutant of " << target << "'s seeds loaded: the mutations changed nothing";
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

} // namespace
} // namespace vkface::fuzz
