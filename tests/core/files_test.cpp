// Replacing a file whole (core/files.hpp): the new contents or the old, never a part, and no temporary file
// left behind whatever failed.
#include "core/files.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace vkface {
namespace {

std::string readText(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::size_t entries(const std::filesystem::path& folder) {
    return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(folder), {}));
}

TEST(ReplaceFile, WritesANewFileAndReplacesAnOldOne) {
    testing::TempDir dir;
    const auto path = dir / "table.json";
    ASSERT_TRUE(replaceFile(path, std::string_view("first")));
    EXPECT_EQ(readText(path), "first");
    ASSERT_TRUE(replaceFile(path, std::string_view("second, longer")));
    EXPECT_EQ(readText(path), "second, longer");
    ASSERT_TRUE(replaceFile(path, std::string_view("")));
    EXPECT_EQ(readText(path), "");
    EXPECT_EQ(entries(dir.path()), 1u) << "a temporary file was left";
}

TEST(ReplaceFile, TheTemporaryFileIsBesideTheTargetWithItsExtension) {
    const std::filesystem::path temp = temporaryFileFor("/data/run/plot.png");
    EXPECT_EQ(temp.parent_path(), "/data/run");
    EXPECT_EQ(temp.extension(), ".png");
    EXPECT_EQ(temp.filename().string().rfind(".plot.", 0), 0u) << temp;
    EXPECT_NE(temp.filename(), "plot.png");
}

// A write that fails halfway (the file size limit, as a full disk would) names the failure and leaves the old
// contents and no temporary file.
TEST(ReplaceFile, AFailedWriteLeavesTheOldContents) {
    testing::TempDir dir;
    const auto path = dir / "cache.bin";
    ASSERT_TRUE(replaceFile(path, std::string_view("old contents")));

    Result<void> written;
    testing::withFileSizeLimit(4096, [&] { written = replaceFile(path, std::string(10000, 'x')); });

    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find("writing " + temporaryFileFor(path).string() + " failed: File too large"),
              std::string::npos)
        << written.error().message;
    EXPECT_EQ(readText(path), "old contents");
    EXPECT_EQ(entries(dir.path()), 1u) << "a temporary file was left";
}

TEST(ReplaceFile, AMissingFolderOrAFolderNameIsAnError) {
    testing::TempDir dir;
    auto missing = replaceFile(dir / "no-such-folder" / "a.json", std::string_view("{}"));
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("No such file or directory (is the folder"), std::string::npos)
        << missing.error().message;
    EXPECT_NE(missing.error().message.find("no-such-folder"), std::string::npos) << missing.error().message;

    auto folder = replaceFile(dir.path() / "", std::string_view("{}"));
    ASSERT_FALSE(folder);
    EXPECT_NE(folder.error().message.find("names a folder, not a file"), std::string::npos) << folder.error().message;
    EXPECT_EQ(entries(dir.path()), 0u);
}

// A target that cannot be replaced (here a folder with files in it) keeps what it had, and the written file
// does not stay beside it.
TEST(ReplaceFile, ATargetThatCannotBeReplacedIsAnErrorAndLeavesNoFile) {
    testing::TempDir dir;
    const auto path = dir / "taken";
    std::filesystem::create_directories(path / "inside");
    auto written = replaceFile(path, std::string_view("text"));
    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find("renaming"), std::string::npos) << written.error().message;
    EXPECT_TRUE(std::filesystem::is_directory(path / "inside"));
    EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(ReplaceFileWith, AWriterThatFailsOrWritesNothingLeavesTheOldFile) {
    testing::TempDir dir;
    const auto path = dir / "plot.png";
    ASSERT_TRUE(replaceFile(path, std::string_view("old picture")));

    auto failed = replaceFileWith(path, [](const std::filesystem::path& temp) -> Result<void> {
        std::ofstream(temp) << "half a pict";
        return makeError("the encoder gave up");
    });
    ASSERT_FALSE(failed);
    EXPECT_EQ(failed.error().message, "the encoder gave up");

    auto nothing = replaceFileWith(path, [](const std::filesystem::path&) -> Result<void> { return {}; });
    ASSERT_FALSE(nothing);
    EXPECT_NE(nothing.error().message.find("made no file"), std::string::npos) << nothing.error().message;
    EXPECT_EQ(readText(path), "old picture");
    EXPECT_EQ(entries(dir.path()), 1u) << "a temporary file was left";

    std::filesystem::path given;
    ASSERT_TRUE(replaceFileWith(path, [&](const std::filesystem::path& temp) -> Result<void> {
        given = temp;
        std::ofstream(temp) << "new picture";
        return {};
    }));
    EXPECT_EQ(given, temporaryFileFor(path));
    EXPECT_EQ(readText(path), "new picture");
    EXPECT_EQ(entries(dir.path()), 1u);
}

} // namespace
} // namespace vkface
