// One command-line convention in every command: numeric flags in a documented range (a negative count is
// refused, not wrapped; NaN and infinity are refused), -o/--out for the output, a missing output folder
// refused before any work with the path named, damaged input files ending in a run-time error that names
// the file (never an internal error), and the conventions stated in `vkface --help`.
#include "tests/cli/program.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

namespace vkface::testing {
namespace {

constexpr int kRunTimeError = 1;
constexpr int kUsageError = 2;

void expectRefused(const std::vector<std::string>& args, int status, const std::string& named) {
    const ProgramRun run = runVkface(args);
    std::string command;
    for (const std::string& a : args) {
        command += a + " ";
    }
    EXPECT_EQ(run.status, status) << command << "\n" << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos)
        << command << ": expected '" << named << "' in: " << run.output;
}

TEST(Conventions, EveryCommandsNumbersHaveARange) {
    expectRefused({"align-bench", "--max-cells", "-1"}, kUsageError, "--max-cells");
    expectRefused({"bench-capture", "--frames", "-1"}, kUsageError, "--frames");
    expectRefused({"model", "init", "--seed", "-1", "-o", "m.onnx"}, kUsageError, "--seed");
    expectRefused({"model", "fc", "--sizes", "-1,10", "-o", "m.onnx"}, kUsageError, "--sizes");
    expectRefused({"record", "--duration", "nan", "-o", "s"}, kUsageError, "--duration");
    expectRefused({"replay", "s", "--speed", "inf"}, kUsageError, "--speed");
    expectRefused({"render-bench", "--warmup", "-1"}, kUsageError, "--warmup");
    expectRefused({"view", "--fps", "nan"}, kUsageError, "--fps");
}

TEST(Conventions, TheOutputFlagIsDashODashDashOut) {
    for (std::vector<std::string> command : {std::vector<std::string>{"render"},
                                             {"align"},
                                             {"record"},
                                             {"model", "init"},
                                             {"model", "fc"},
                                             {"dataset", "sheet"},
                                             {"dataset", "from-session"}}) {
        command.push_back("--help");
        const ProgramRun run = runVkface(command);
        EXPECT_EQ(run.status, 0) << command[0] << run.output;
        EXPECT_NE(run.output.find("-o,--out"), std::string::npos) << command[0] << ": " << run.output;
    }
}

// A synthetic subject's session is written beside its folder and moved there whole, with its labels and voice:
// no session without truth.csv is ever left under its name, and an existing one is replaced only with --force.
TEST(Conventions, ASynthSessionAppearsWhole) {
    TempDir dir;
    const std::filesystem::path session = dir / "subject";
    const std::vector<std::string> args = {"synth",       "--session", session.string(), "--seconds", "0.5",
                                           "--sentences", "1",         "--cameras",      "mouth",     "--quiet"};
    const ProgramRun first = runVkface(args);
    ASSERT_EQ(first.status, 0) << first.output;
    EXPECT_TRUE(std::filesystem::is_regular_file(session / "truth.csv"));
    EXPECT_TRUE(std::filesystem::is_regular_file(session / "voice.wav"));
    EXPECT_TRUE(std::filesystem::is_regular_file(session / "manifest.json"));
    EXPECT_FALSE(std::filesystem::exists(dir / "subject.partial")) << "the folder it was written in is left behind";
    const std::string truth = fileBytes(session / "truth.csv");
    expectRefused(args, kRunTimeError, "--force");
    EXPECT_EQ(fileBytes(session / "truth.csv"), truth) << "a refused run changed the session";
}

TEST(Conventions, AMissingOutputFolderIsRefusedWithItsPath) {
    TempDir dir;
    const std::string missing = (dir / "no-such-folder").string();
    expectRefused({"render", "--view", "mouth", "-o", missing + "/x.png"}, kUsageError, missing);
    expectRefused({"render", "--view", "mouth", "--output", missing + "/x.png"}, kUsageError, missing); // old spelling
    expectRefused({"align", "--reference", "r.wav", "-o", missing + "/x.csv"}, kUsageError, missing);
    expectRefused({"model", "fc", "--sizes", "8,4", "-o", missing + "/fc.onnx"}, kUsageError, missing);
    expectRefused({"record", "-o", missing + "/session"}, kUsageError, missing);
    expectRefused({"replay", "s", "--export-audio", missing + "/a.wav"}, kUsageError, missing);
    EXPECT_FALSE(std::filesystem::exists(missing));
}

TEST(Conventions, ARefusedFlagLeavesAnExistingOutputAsItWas) {
    TempDir dir;
    const std::filesystem::path model = dir / "fc.onnx";
    std::ofstream(model, std::ios::binary) << "the user's old model";
    expectRefused({"model", "fc", "--sizes", "-1,10", "-o", model.string()}, kUsageError, "--sizes");
    EXPECT_EQ(fileBytes(model), "the user's old model");
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(Conventions, ADamagedSessionIsARunTimeErrorNamingTheFile) {
    TempDir dir;
    // Fields of the wrong type once escaped as nlohmann::json::type_error (an "internal error", status 3).
    std::ofstream(dir / "manifest.json") << R"({"format": 5, "version": "1", "streams": {}})";
    expectRefused({"replay", dir.path().string(), "--fast"}, kRunTimeError, "manifest.json");
    std::ofstream(dir / "manifest.json") << R"({"format": "vkface-session", "version": 1, "streams": {"imu": 7}})";
    expectRefused({"replay", dir.path().string(), "--fast"}, kRunTimeError, "manifest.json");
}

// The dataset of the dataset fuzz target's seed, written out as its files (tests/fuzz/targets.hpp).
void writeSeedDataset(const std::filesystem::path& folder, const std::string& description) {
    std::string bytes = fileBytes("tests/fuzz/corpus/dataset/seed_two_cameras_with_gaze");
    const char* files[] = {"dataset.json",     "mouth/labels.csv", "mouth/index.csv",
                           "mouth/000000.png", "mouth/000001.png", "eye/labels.csv",
                           "eye/index.csv",    "eye/000000.png",   "eye/gaze.csv"};
    std::filesystem::create_directories(folder / "mouth");
    std::filesystem::create_directories(folder / "eye");
    const std::string separator = "\n--8<--\n";
    for (const char* file : files) {
        const std::size_t end = std::min(bytes.find(separator), bytes.size());
        std::ofstream(folder / file, std::ios::binary) << bytes.substr(0, end);
        bytes.erase(0, std::min(end + separator.size(), bytes.size()));
    }
    if (!description.empty()) {
        std::ofstream(folder / "dataset.json", std::ios::binary) << description;
    }
}

TEST(Conventions, ADatasetsDescriptionIsShownOrRefusedNeverAnInternalError) {
    TempDir dir;
    writeSeedDataset(dir / "set", "");
    const ProgramRun info = runVkface({"dataset", "info", (dir / "set").string()});
    EXPECT_EQ(info.status, 0) << info.output;
    EXPECT_NE(info.output.find("gaze: recorded for every eye frame"), std::string::npos) << info.output;
    // What only `info` reads, of the wrong type or missing, once escaped as a JSON exception (status 3).
    std::string description = fileBytes(dir / "set" / "dataset.json");
    const auto replace = [&](const std::string& from, const std::string& to) {
        ASSERT_NE(description.find(from), std::string::npos) << from;
        description.replace(description.find(from), from.size(), to);
    };
    replace("\"generator\": \"vkface synth 1\"", "\"generator\": 7");
    replace("\"made\"", "\"mad\"");
    replace("\"identities\"", "\"identity\"");
    writeSeedDataset(dir / "odd", description);
    const ProgramRun odd = runVkface({"dataset", "info", (dir / "odd").string()});
    EXPECT_EQ(odd.status, 0) << odd.output;
    EXPECT_NE(odd.output.find("training identities: 1"), std::string::npos) << odd.output;
    // What the reader needs, damaged: a run-time error naming the file.
    writeSeedDataset(dir / "bad", R"({"complete": true, "sequences": [{"identity": -1}], "cameras": {}})");
    expectRefused({"dataset", "info", (dir / "bad").string()}, kRunTimeError, "dataset.json");
}

TEST(Conventions, TheHelpStatesTheExitStatusesAndConventions) {
    const ProgramRun run = runVkface({"--help"});
    EXPECT_EQ(run.status, 0) << run.output;
    for (const char* text :
         {"Exit status: 0 success, 1 run-time error", "2 usage", "3 internal", "-o/--out", "OPENCV_LOG_LEVEL"}) {
        EXPECT_NE(run.output.find(text), std::string::npos) << text << " in: " << run.output;
    }
}

} // namespace
} // namespace vkface::testing
