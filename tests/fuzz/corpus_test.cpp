// Replays each fuzz target's kept inputs (tests/fuzz/corpus/<target>/, README.md there) through the entry
// point the fuzzer ran: every input must load or fail with a message, never crash. seed_* inputs must load;
// bad_* inputs must be refused; crash_* inputs (what the fuzzer found, kept after the fix) may do either.
#include "tests/fuzz/targets.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <vector>

namespace vkface::fuzz {
namespace {

void replayCorpus(const std::string& target, bool (*entry)(Bytes)) {
    const std::filesystem::path corpus = std::filesystem::path("tests/fuzz/corpus") / target;
    ASSERT_TRUE(std::filesystem::is_directory(corpus)) << corpus;
    int seeds = 0, files = 0;
    for (const auto& item : std::filesystem::directory_iterator(corpus)) {
        const std::string name = item.path().filename().string();
        if (name == "README.md") {
            continue;
        }
        std::ifstream in(item.path(), std::ios::binary);
        const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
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

} // namespace
} // namespace vkface::fuzz
