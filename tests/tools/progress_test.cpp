#include "tools/lib/progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace vkface::tools {
namespace {

TEST(ProgressLine, CountsRateAndTimeLeft) {
    EXPECT_EQ(progressLine("rendering", "frames", 120, 300, 4.0), "rendering: 120/300 frames, 30 frames/s, 6 s left");
    EXPECT_EQ(progressLine("bench", "runs", 10, 0, 2.0), "bench: 10 runs, 5 runs/s");
    EXPECT_EQ(progressLine("replay", "frames", 0, 100, 0.0), "replay: 0/100 frames");
    EXPECT_EQ(progressLine("align", "files", 1, 201, 10.0), "align: 1/201 files, 0.1 files/s, 33 min 20 s left");
    EXPECT_EQ(progressLine("align", "files", 300, 300, 10.0), "align: 300/300 files, 30 files/s");
}

// What was written to `f`, which is closed.
std::string readAndClose(std::FILE* f) {
    std::rewind(f);
    std::string text;
    for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) {
        text += static_cast<char>(c);
    }
    std::fclose(f);
    return text;
}

std::string written(bool enabled) {
    std::FILE* f = std::tmpfile();
    {
        Progress p("rendering", 3, "frames", f, enabled);
        p.update(1);
        p.update(2); // within 100 ms of the last line: not drawn
        p.update(3); // the last item: drawn
    }
    return readAndClose(f);
}

TEST(Progress, DrawsInPlaceAndClearsTheLine) {
    const std::string text = written(true);
    EXPECT_EQ(text.find("rendering: 1/3 frames"), 1u) << text;
    EXPECT_EQ(text.find("2/3"), std::string::npos) << text;
    EXPECT_NE(text.find("rendering: 3/3 frames"), std::string::npos) << text;
    EXPECT_TRUE(text.ends_with("\r\x1b[K")) << text;
}

TEST(Progress, WritesNothingWhenNotATerminal) {
    EXPECT_EQ(written(false), "");
}

std::string stages(bool enabled) {
    std::FILE* f = std::tmpfile();
    {
        Progress p("aligning", 0, "", f, enabled);
        p.stage("reading the audio");
        p.stage("searching the alignment");
    }
    return readAndClose(f);
}

TEST(Progress, StagesNameTheStageAndTheTimeSoFar) {
    const std::string text = stages(true);
    EXPECT_EQ(text.find("\raligning: reading the audio, 0 s so far\x1b[K"), 0u) << text;
    EXPECT_NE(text.find("\raligning: searching the alignment, 0 s so far\x1b[K"), std::string::npos) << text;
    EXPECT_TRUE(text.ends_with("\r\x1b[K")) << text;
    EXPECT_EQ(stages(false), "");
}

} // namespace
} // namespace vkface::tools
