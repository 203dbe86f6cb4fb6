// Hostile and mistaken input to the vkface program: every command ends with a message and an exit status
// (0 success, 1 run-time error, 2 usage error: tools/main.cpp), a value outside its range is refused with the
// flag's name and the range, and a failed command leaves an existing output file as it was, byte for byte.
#include "tests/cli/program.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace vkface::testing {
namespace {

constexpr int kRunTimeError = 1;
constexpr int kUsageError = 2;

void expectRefused(const std::vector<std::string>& args, int status, const std::string& named) {
    const ProgramRun run = runVkface(args);
    EXPECT_EQ(run.status, status) << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos) << "expected '" << named << "' in: " << run.output;
}

TEST(CommandLine, BareVkfacePrintsTheHelp) {
    const ProgramRun run = runVkface({});
    EXPECT_EQ(run.status, 0) << run.output;
    EXPECT_NE(run.output.find("render"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("--version"), std::string::npos) << run.output;
}

TEST(CommandLine, VersionIsTheProjects) {
    const ProgramRun run = runVkface({"--version"});
    EXPECT_EQ(run.status, 0) << run.output;
    EXPECT_EQ(run.output, std::string("vkface ") + VKFACE_TEST_VERSION + "\n");
}

TEST(CommandLine, AnUnknownCommandSaysSoAndListsTheCommands) {
    const ProgramRun run = runVkface({"rendr", "-o", "x.png"});
    EXPECT_EQ(run.status, kUsageError) << run.output;
    EXPECT_NE(run.output.find("'rendr' is not a command"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("render"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("bench"), std::string::npos) << run.output;
}

TEST(CommandLine, AnUnknownFlagIsAUsageError) {
    expectRefused({"render", "--bogus"}, kUsageError, "--bogus");
}

TEST(CommandLine, ValuesOutsideTheirRangeAreRefusedWithTheFlag) {
    expectRefused({"render", "--room", "-1", "-o", "x.png"}, kUsageError, "--room");
    expectRefused({"render", "--leds", "nan", "-o", "x.png"}, kUsageError, "--leds");
    expectRefused({"render", "--width", "0", "-o", "x.png"}, kUsageError, "--width");
    expectRefused({"render", "--fps", "inf", "-o", "x.mp4"}, kUsageError, "--fps");
    // A negative count is not wrapped into a huge one (it once made bench run "forever").
    expectRefused({"bench", "--warmup", "-1"}, kUsageError, "--warmup");
    expectRefused({"bench", "--runs", "-5"}, kUsageError, "--runs");
    expectRefused({"align", "--fps", "1e9"}, kUsageError, "--fps");
    expectRefused({"align", "--fft-size", "1000000000"}, kUsageError, "--fft-size");
}

TEST(CommandLine, WeightsThatAreNotNumbersInTheirRangeAreRefused) {
    TempDir dir;
    for (const char* shape : {"jawOpen=nan", "jawOpen=inf", "jawOpen=-3", "jawOpen=40"}) {
        expectRefused({"render", "--view", "mouth", "--shape", shape, "-o", (dir / "x.png").string()}, kRunTimeError,
                      "within [0, 1]");
        EXPECT_FALSE(std::filesystem::exists(dir / "x.png")) << shape;
    }
}

TEST(CommandLine, SizesTooLargeForAModelAreAnErrorNotAnAbort) {
    TempDir dir;
    expectRefused({"model", "fc", "--sizes", "100000,100000", "--out", (dir / "fc.onnx").string()}, kRunTimeError,
                  "parameters");
}

class FailedRender : public ::testing::Test {
protected:
    // A weights file whose second row is broken: the command fails after rendering one frame.
    std::filesystem::path weights(const std::string& rows) {
        const std::filesystem::path p = dir_ / "weights.csv";
        std::ofstream(p) << "frame,time,jawOpen,neutral\n" << rows;
        return p;
    }
    std::filesystem::path existing(const std::string& name) {
        const std::filesystem::path p = dir_ / name;
        std::ofstream(p, std::ios::binary) << "the user's old file, which must survive";
        return p;
    }
    void expectUnchanged(const std::filesystem::path& p) {
        EXPECT_EQ(fileBytes(p), "the user's old file, which must survive") << p;
        for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
            const std::string name = entry.path().filename().string();
            EXPECT_TRUE(name == "weights.csv" || name == p.filename().string()) << "left behind: " << name;
        }
    }
    TempDir dir_;
};

TEST_F(FailedRender, LeavesAnExistingVideoAsItWas) {
    const std::filesystem::path csv = weights("0,0,0.5,0\n1,0.033,oops,0\n");
    const std::filesystem::path video = existing("existing.mp4");
    const ProgramRun run = runVkface({"render", "--view", "mouth", "--width", "64", "--height", "48", "--weights",
                                      csv.string(), "-o", video.string()});
    EXPECT_EQ(run.status, kRunTimeError) << run.output;
    EXPECT_NE(run.output.find("weights.csv"), std::string::npos) << run.output;
    expectUnchanged(video);
}

TEST_F(FailedRender, SeveralRowsToOnePngLeaveItAsItWas) {
    const std::filesystem::path csv = weights("0,0,0.5,0\n1,0.033,0.6,0\n");
    const std::filesystem::path png = existing("existing.png");
    const ProgramRun run = runVkface({"render", "--view", "mouth", "--width", "64", "--height", "48", "--weights",
                                      csv.string(), "-o", png.string()});
    EXPECT_EQ(run.status, kRunTimeError) << run.output;
    EXPECT_NE(run.output.find("existing.png"), std::string::npos) << run.output;
    expectUnchanged(png);
}

TEST_F(FailedRender, NoRowsIsAnErrorNotZeroFrames) {
    const std::filesystem::path csv = weights("");
    const std::filesystem::path video = existing("existing.mkv");
    const ProgramRun run = runVkface({"render", "--view", "mouth", "--width", "64", "--height", "48", "--weights",
                                      csv.string(), "-o", video.string()});
    EXPECT_EQ(run.status, kRunTimeError) << run.output;
    EXPECT_NE(run.output.find("no frames"), std::string::npos) << run.output;
    expectUnchanged(video);
}

TEST_F(FailedRender, ASequenceIsPutInPlaceOnlyWhenComplete) {
    const std::filesystem::path csv = weights("0,0,0.5,0\n1,0.033,0.6,0\n2,0.067,oops,0\n");
    const std::filesystem::path first = existing("frame_00000.png");
    const ProgramRun failed = runVkface({"render", "--view", "mouth", "--width", "64", "--height", "48", "--weights",
                                         csv.string(), "-o", (dir_ / "frame_%05d.png").string()});
    EXPECT_EQ(failed.status, kRunTimeError) << failed.output;
    expectUnchanged(first);

    weights("0,0,0.5,0\n1,0.033,0.6,0\n");
    const ProgramRun done = runVkface({"render", "--view", "mouth", "--width", "64", "--height", "48", "--weights",
                                       csv.string(), "-o", (dir_ / "frame_%05d.png").string()});
    ASSERT_EQ(done.status, 0) << done.output;
    EXPECT_NE(fileBytes(first), "the user's old file, which must survive");
    EXPECT_TRUE(std::filesystem::exists(dir_ / "frame_00001.png"));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "frame_00002.png"));
}

} // namespace
} // namespace vkface::testing
