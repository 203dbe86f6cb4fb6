#include "synth/dataset.hpp"

#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace vkface::synth {
namespace {

namespace fs = std::filesystem;
using testing::testTake;
using testing::writeTestDataset;

class DatasetTest : public vkface::testing::DeviceTest {};

std::string bytesOf(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Every file of a folder, by relative path, with its contents.
std::map<std::string, std::string> filesOf(const fs::path& folder) {
    std::map<std::string, std::string> files;
    for (const auto& entry : fs::recursive_directory_iterator(folder)) {
        if (entry.is_regular_file()) {
            files[fs::relative(entry.path(), folder).string()] = bytesOf(entry.path());
        }
    }
    return files;
}

std::string openError(const fs::path& folder) {
    const Result<Dataset> d = Dataset::open(folder);
    return d ? std::string("(opened)") : d.error().message;
}

TEST_F(DatasetTest, TheReaderSeesFramesLabelsIdentitiesAndSequences) {
    vkface::testing::TempDir dir("synth_dataset");
    ASSERT_TRUE(writeTestDataset(device(), dir / "set",
                                 {testTake(11, Split::Training, 0.3), testTake(12, Split::HeldOut, 0.2)}));
    const Result<Dataset> d = Dataset::open(dir / "set");
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_EQ(d->frames(Camera::Mouth), 9u + 6u);
    EXPECT_EQ(d->frames(Camera::Eye), 18u + 12u);
    ASSERT_EQ(d->sequences().size(), 2u);
    EXPECT_EQ(d->identityOf(Camera::Mouth, 8), 11u);
    EXPECT_EQ(d->identityOf(Camera::Mouth, 9), 12u);
    EXPECT_EQ(d->splitOf(Camera::Eye, 29), Split::HeldOut);
    // I^(t-k): k earlier within the sequence, never reaching into the one before.
    EXPECT_EQ(d->previous(Camera::Mouth, 5, 3), 2u);
    EXPECT_EQ(d->previous(Camera::Mouth, 10, 3), 9u);
    EXPECT_EQ(d->previous(Camera::Mouth, 1, 3), 0u);

    const rig::LabelTable& labels = d->labels(Camera::Mouth);
    ASSERT_EQ(labels.shapes.size(), rig::kShapeCount);
    const std::size_t jaw = *rig::indexOf("jawOpen");
    EXPECT_NEAR(labels.weight(4, jaw), testing::testMoment(4 / 30.0).weights[jaw], 1e-6);
    EXPECT_GT(labels.times[9], labels.times[8] + 0.5) << "sequences are laid end to end with a gap";
    // The eye frames' gaze, in eye/gaze.csv beside the labels (degrees, to a thousandth).
    for (std::uint64_t i : {0u, 5u, 17u}) {
        ASSERT_TRUE(d->gaze(i)) << i;
        const renderer::Gaze truth = testing::testMoment(static_cast<double>(i) / 60.0).gaze;
        EXPECT_NEAR(d->gaze(i)->yaw, truth.yaw, 1e-4) << i;
        EXPECT_NEAR(d->gaze(i)->pitch, truth.pitch, 1e-4) << i;
    }
    EXPECT_FALSE(d->gaze(d->frames(Camera::Eye)));

    const Result<renderer::Image> mouth = d->image(Camera::Mouth, 3);
    ASSERT_TRUE(mouth) << mouth.error().message;
    EXPECT_EQ(mouth->channels, 3u);
    EXPECT_EQ(mouth->width, storedLayout(Camera::Mouth).width);
    const Result<renderer::Image> eye = d->image(Camera::Eye, 3);
    ASSERT_TRUE(eye) << eye.error().message;
    EXPECT_EQ(eye->channels, 1u);
    // The frames show something: a lit face, not a cleared image.
    double mean = 0;
    for (std::uint8_t v : mouth->pixels) {
        mean += v;
    }
    EXPECT_GT(mean / static_cast<double>(mouth->pixels.size()), 20.0);
    EXPECT_TRUE(d->verify()) << "every frame decodes";
}

TEST_F(DatasetTest, TheSameTakesGiveTheSameBytes) {
    vkface::testing::TempDir dir("synth_determinism");
    ASSERT_TRUE(writeTestDataset(device(), dir / "a", {testTake(21, Split::Training, 0.2)}));
    ASSERT_TRUE(writeTestDataset(device(), dir / "b", {testTake(21, Split::Training, 0.2)}));
    const auto a = filesOf(dir / "a");
    const auto b = filesOf(dir / "b");
    EXPECT_GT(a.size(), 20u);
    EXPECT_TRUE(a == b) << "two runs wrote different files";

    ASSERT_TRUE(writeTestDataset(device(), dir / "c", {testTake(22, Split::Training, 0.2)}));
    EXPECT_NE(bytesOf(dir / "a" / "mouth" / "000001.png"), bytesOf(dir / "c" / "mouth" / "000001.png"))
        << "another identity looks different";
}

TEST_F(DatasetTest, AnExistingFolderIsRefusedUnlessForced) {
    vkface::testing::TempDir dir("synth_force");
    fs::create_directories(dir / "set");
    std::ofstream(dir / "set" / "keep.txt") << "mine";
    DatasetOptions options;
    options.eye = false;
    const Result<std::unique_ptr<DatasetWriter>> refused = DatasetWriter::create(dir / "set", options);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("exists already"), std::string::npos);
    EXPECT_NE(refused.error().message.find("--force"), std::string::npos);
    EXPECT_TRUE(fs::exists(dir / "set" / "keep.txt"));

    options.force = true;
    ASSERT_TRUE(writeTestDataset(device(), dir / "set", {testTake(31, Split::Training, 0.1)}, options));
    EXPECT_FALSE(fs::exists(dir / "set" / "keep.txt"));
    const Result<Dataset> d = Dataset::open(dir / "set");
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_FALSE(d->has(Camera::Eye));
    EXPECT_EQ(d->frames(Camera::Mouth), 3u);
}

class DamagedDatasetTest : public DatasetTest {
protected:
    void SetUp() override {
        DatasetTest::SetUp();
        ASSERT_TRUE(writeTestDataset(device(), dir_ / "set", {testTake(41, Split::Training, 0.2)}));
        ASSERT_TRUE(Dataset::open(dir_ / "set"));
    }
    fs::path path(const std::string& name) const { return dir_ / "set" / name; }
    vkface::testing::TempDir dir_{"synth_damaged"};
};

TEST_F(DamagedDatasetTest, ATruncatedImageIsNamed) {
    fs::resize_file(path("mouth/000004.png"), fs::file_size(path("mouth/000004.png")) / 2);
    const std::string error = openError(dir_ / "set");
    EXPECT_NE(error.find("mouth/000004.png"), std::string::npos) << error;
    EXPECT_NE(error.find("truncated"), std::string::npos) << error;
}

TEST_F(DamagedDatasetTest, AMissingImageIsNamed) {
    fs::remove(path("eye/000007.png"));
    const std::string error = openError(dir_ / "set");
    EXPECT_NE(error.find("eye/000007.png is missing"), std::string::npos) << error;
}

TEST_F(DamagedDatasetTest, ACorruptedImageIsNamedWhenRead) {
    std::string bytes = bytesOf(path("mouth/000002.png"));
    for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i) {
        bytes[i] = static_cast<char>(~bytes[i]);
    }
    std::ofstream(path("mouth/000002.png"), std::ios::binary) << bytes;
    const Result<Dataset> d = Dataset::open(dir_ / "set");
    ASSERT_TRUE(d) << "the same size: open() cannot tell";
    const Result<void> verified = d->verify();
    ASSERT_FALSE(verified);
    EXPECT_NE(verified.error().message.find("mouth/000002.png is damaged"), std::string::npos)
        << verified.error().message;
    EXPECT_TRUE(d->image(Camera::Mouth, 1));
}

TEST_F(DamagedDatasetTest, TruncatedOrCorruptedLabelsAreNamed) {
    const std::string labels = bytesOf(path("mouth/labels.csv"));
    std::ofstream(path("mouth/labels.csv"), std::ios::binary) << labels.substr(0, labels.size() * 2 / 3);
    std::string error = openError(dir_ / "set");
    EXPECT_NE(error.find("mouth/labels.csv"), std::string::npos) << error;

    std::string corrupted = labels;
    corrupted[labels.size() / 2] = 'x';
    std::ofstream(path("mouth/labels.csv"), std::ios::binary) << corrupted;
    error = openError(dir_ / "set");
    EXPECT_NE(error.find("mouth/labels.csv, line"), std::string::npos) << error;
}

TEST_F(DamagedDatasetTest, AnIncompleteDatasetIsRefused) {
    nlohmann::json d = nlohmann::json::parse(bytesOf(path("dataset.json")));
    d["complete"] = false;
    d["status"] = "writing mouth/000009.png failed";
    std::ofstream(path("dataset.json")) << d.dump();
    const std::string error = openError(dir_ / "set");
    EXPECT_NE(error.find("dataset.json says the dataset is incomplete (writing mouth/000009.png failed)"),
              std::string::npos)
        << error;
    fs::remove(path("dataset.json"));
    EXPECT_NE(openError(dir_ / "set").find("dataset.json is missing"), std::string::npos);
}

// A disk that fills up halfway leaves a dataset that says it is incomplete, and the reader refuses it.
TEST_F(DatasetTest, AFullDiskLeavesADatasetMarkedIncomplete) {
    vkface::testing::TempDir dir("synth_full");
    Result<void> written;
    vkface::testing::withFileSizeLimit(
        3000, [&] { written = writeTestDataset(device(), dir / "set", {testTake(51, Split::Training, 0.3)}); });
    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find("incomplete"), std::string::npos) << written.error().message;
    const nlohmann::json d = nlohmann::json::parse(bytesOf(dir / "set" / "dataset.json"));
    EXPECT_FALSE(d.at("complete").get<bool>());
    EXPECT_NE(d.at("status").get<std::string>().find("failed"), std::string::npos) << d.dump();
    EXPECT_NE(openError(dir / "set").find("incomplete"), std::string::npos);
}

} // namespace
} // namespace vkface::synth
