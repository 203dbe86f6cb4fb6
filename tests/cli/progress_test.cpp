// Progress and --verbose, the same in every command: progress lines are drawn only on a terminal (these runs
// capture the output through a pipe, so none may appear), and the global --verbose is accepted before or
// after any command and shows more (per-stage timings, every tuning candidate).
#include "tests/cli/program.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace vkface::testing {
namespace {

// What a progress line is drawn with (tools/lib/progress.cpp); never in redirected output.
bool hasProgressLine(const std::string& output) {
    return output.find('\r') != std::string::npos || output.find("\x1b[K") != std::string::npos;
}

// The commands `vkface ARGS --help` lists ("Subcommands:").
std::vector<std::string> listedCommands(std::vector<std::string> args) {
    args.push_back("--help");
    const ProgramRun help = runVkface(args);
    std::vector<std::string> names;
    const std::size_t list = help.output.find("Subcommands:");
    if (list == std::string::npos) {
        return names;
    }
    std::istringstream lines(help.output.substr(list));
    std::string line;
    std::getline(lines, line);
    while (std::getline(lines, line) && line.starts_with("  ")) {
        std::istringstream words(line);
        std::string name;
        if (words >> name) {
            names.push_back(name);
        }
    }
    return names;
}

// Every command and nested command ("dataset info"), with what it requires before it looks at other flags.
std::vector<std::vector<std::string>> everyCommand() {
    const std::map<std::string, std::vector<std::string>> required = {
        {"record", {"-o", "x"}},
        {"replay", {"s"}},
        {"dataset info", {"d"}},
        {"dataset sheet", {"d", "-o", "s.png"}},
        {"dataset from-session", {"s", "--labels", "l.csv", "-o", "d"}},
        {"dataset augment-sheet", {"d", "-o", "s.png"}},
        {"eval", {"--model", "m", "--dataset", "d"}},
        {"train", {"--dataset", "d", "--network", "mouth", "-o", "m.onnx"}},
        {"model info", {"m.onnx"}},
        {"model init", {"-o", "m.onnx"}},
        {"model fc", {"--sizes", "8,4", "-o", "m.onnx"}},
    };
    std::vector<std::vector<std::string>> out;
    for (const std::string& name : listedCommands({})) {
        const std::vector<std::string> nested = listedCommands({name});
        for (const std::string& sub : nested.empty() ? std::vector<std::string>{""} : nested) {
            std::vector<std::string> command = {name};
            if (!sub.empty()) {
                command.push_back(sub);
            }
            const auto extra = required.find(sub.empty() ? name : name + " " + sub);
            if (extra != required.end()) {
                command.insert(command.end(), extra->second.begin(), extra->second.end());
            }
            out.push_back(command);
        }
    }
    return out;
}

void expectOnlyTheUnknownFlagNamed(const std::vector<std::string>& args) {
    const ProgramRun run = runVkface(args);
    EXPECT_EQ(run.status, 2) << args[0] << " " << args[1] << ": " << run.output;
    EXPECT_NE(run.output.find("--no-such-flag"), std::string::npos) << args[1] << ": " << run.output;
    EXPECT_EQ(run.output.find("--verbose"), std::string::npos) << args[1] << ": " << run.output;
}

TEST(Verbose, IsAcceptedAfterEveryCommandAndBeforeIt) {
    const std::vector<std::vector<std::string>> commands = everyCommand();
    ASSERT_GT(commands.size(), 20u) << "the commands listed by --help";
    // An unknown flag makes each command stop before doing anything; the message must name only it.
    for (std::vector<std::string> command : commands) {
        command.push_back("--no-such-flag");
        command.push_back("--verbose");
        expectOnlyTheUnknownFlagNamed(command);
    }
    expectOnlyTheUnknownFlagNamed({"--verbose", "align", "--no-such-flag"});
}

// A 16 kHz mono WAV: silence, 1.2 s of a voiced sound whose pitch and loudness move like speech, silence.
void writeSpeechLikeWav(const std::filesystem::path& path) {
    constexpr int kRate = 16000;
    std::vector<std::int16_t> samples(static_cast<std::size_t>(1.6 * kRate), 0);
    double phase = 0;
    for (std::size_t i = static_cast<std::size_t>(0.2 * kRate); i < static_cast<std::size_t>(1.4 * kRate); ++i) {
        const double t = static_cast<double>(i) / kRate;
        phase += 2 * M_PI * (140 + 60 * std::sin(2 * M_PI * 1.7 * t)) / kRate;
        const double envelope = 0.5 + 0.5 * std::sin(2 * M_PI * 3.1 * t);
        double v = 0;
        for (int h = 1; h <= 8; ++h) {
            v += std::sin(h * phase) / h;
        }
        samples[i] = static_cast<std::int16_t>(8000 * envelope * v);
    }
    std::ofstream out(path, std::ios::binary);
    const auto u32 = [&](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    const auto u16 = [&](std::uint16_t v) { out.write(reinterpret_cast<const char*>(&v), 2); };
    const auto bytes = static_cast<std::uint32_t>(samples.size() * 2);
    out.write("RIFF", 4), u32(36 + bytes), out.write("WAVEfmt ", 8), u32(16), u16(1), u16(1), u32(kRate),
        u32(kRate * 2), u16(2), u16(16), out.write("data", 4), u32(bytes);
    out.write(reinterpret_cast<const char*>(samples.data()), bytes);
}

TEST(Progress, AlignmentIsQuietWhenRedirectedAndVerboseShowsItsStages) {
    TempDir dir;
    writeSpeechLikeWav(dir / "ref.wav");
    std::ofstream labels(dir / "ref.csv");
    labels << "frame,time,jawOpen,neutral\n";
    for (int f = 0; f < 48; ++f) {
        labels << f << "," << f / 30.0 << "," << 0.5 + 0.5 * std::sin(f * 0.3) << ",0\n";
    }
    labels.close();
    const std::vector<std::string> args = {"align",
                                           "--reference",
                                           (dir / "ref.wav").string(),
                                           "--reference-labels",
                                           (dir / "ref.csv").string(),
                                           "--subject",
                                           (dir / "ref.wav").string(),
                                           "-o",
                                           (dir / "out.csv").string()};
    const ProgramRun plain = runVkface(args);
    ASSERT_EQ(plain.status, 0) << plain.output;
    EXPECT_FALSE(hasProgressLine(plain.output)) << plain.output;
    EXPECT_EQ(plain.output.find("stages:"), std::string::npos) << plain.output;

    std::vector<std::string> verbose = args;
    verbose.push_back("--verbose");
    const ProgramRun more = runVkface(verbose);
    ASSERT_EQ(more.status, 0) << more.output;
    EXPECT_FALSE(hasProgressLine(more.output)) << more.output;
    EXPECT_NE(more.output.find("stages: reading"), std::string::npos) << more.output;
    EXPECT_NE(more.output.find("DTW"), std::string::npos) << more.output;
}

TEST(Progress, TuningIsQuietWhenRedirectedAndVerboseListsTheCandidates) {
    TempDir dir;
    const std::string model = (dir / "fc.onnx").string();
    ASSERT_EQ(runVkface({"model", "fc", "--sizes", "16,8", "-o", model}).status, 0);
    // Tunings go to a cache of the tests' own (the user's stays as it was); the tests' shared one keeps the
    // device's roofline from run to run.
    const char* testCache = std::getenv("VKFACE_TEST_CACHE_DIR");
    const std::filesystem::path cache = testCache ? std::filesystem::path(testCache) / "cli-tuning" : dir / "cache";
    ::setenv("VKFACE_CACHE_DIR", cache.c_str(), 1);
    const std::vector<std::string> args = {"bench", "--model", model, "--tune",   "--tune-runs",
                                           "1",     "--runs",  "1",   "--warmup", "0"};
    const ProgramRun plain = runVkface(args);
    ASSERT_EQ(plain.status, 0) << plain.output;
    EXPECT_FALSE(hasProgressLine(plain.output)) << plain.output;
    EXPECT_EQ(plain.output.find("  tuning "), std::string::npos) << plain.output;

    std::vector<std::string> verbose = args;
    verbose.insert(verbose.begin(), "--verbose");
    const ProgramRun more = runVkface(verbose);
    ::unsetenv("VKFACE_CACHE_DIR");
    ASSERT_EQ(more.status, 0) << more.output;
    EXPECT_FALSE(hasProgressLine(more.output)) << more.output;
    EXPECT_NE(more.output.find("  tuning "), std::string::npos) << more.output;
}

} // namespace
} // namespace vkface::testing
