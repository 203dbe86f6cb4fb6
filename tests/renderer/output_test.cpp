// Images and videos written by the renderer, and rig weights read from the dataset's CSV labels.
#include "renderer/image_io.hpp"
#include "renderer/weight_csv.hpp"
#include "rig/rig.hpp"

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <sstream>
#include <unistd.h>

namespace vkface::renderer {
namespace {

Image gradient(std::uint32_t w, std::uint32_t h, std::uint32_t channels, int shift) {
    Image image{w, h, channels, {}};
    for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
            for (std::uint32_t c = 0; c < channels; ++c) {
                image.pixels.push_back(static_cast<std::uint8_t>((x * 7 + y * 3 + c * 60 + shift) % 256));
            }
        }
    }
    return image;
}

class OutputFiles : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ =
            std::filesystem::temp_directory_path() / ("vkface-output-" + std::to_string(::getpid()) + "-" +
                                                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }
    std::filesystem::path dir_;
};

TEST_F(OutputFiles, PngRoundTripsExactly) {
    for (std::uint32_t channels : {1u, 3u}) {
        const Image image = gradient(37, 23, channels, 5);
        const std::filesystem::path path = dir_ / ("image" + std::to_string(channels) + ".png");
        ASSERT_TRUE(writePng(path, image));
        auto back = readPng(path, channels);
        ASSERT_TRUE(back) << back.error().message;
        EXPECT_EQ(back->pixels, image.pixels);
        EXPECT_EQ(compareImages(image, *back, 0).maxAbs, 0u);
    }
}

TEST_F(OutputFiles, PngIntoAMissingFolderIsAnError) {
    auto r = writePng(dir_ / "no" / "such" / "folder.png", gradient(4, 4, 3, 0));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("could not write the image"), std::string::npos) << r.error().message;
}

TEST_F(OutputFiles, VideoHoldsEveryFrame) {
    const std::filesystem::path path = dir_ / "frames.mkv";
    auto video = VideoWriter::open(path, 64, 48, 30.0);
    ASSERT_TRUE(video) << video.error().message;
    for (int i = 0; i < 5; ++i) {
        ASSERT_TRUE(video->write(gradient(64, 48, 3, i * 40)));
    }
    auto wrongSize = video->write(gradient(32, 48, 3, 0));
    ASSERT_FALSE(wrongSize);
    EXPECT_NE(wrongSize.error().message.find("32×48"), std::string::npos) << wrongSize.error().message;
    ASSERT_TRUE(video->close());

    cv::VideoCapture in(path.string());
    ASSERT_TRUE(in.isOpened());
    int frames = 0;
    cv::Mat frame;
    while (in.read(frame)) {
        EXPECT_EQ(frame.cols, 64);
        EXPECT_EQ(frame.rows, 48);
        ++frames;
    }
    EXPECT_EQ(frames, 5);
    EXPECT_FALSE(VideoWriter::open(dir_ / "frames.gif", 64, 48, 30.0)) << "an unknown container is an error";
}

TEST(WeightCsv, ReadsSubsetsInAnyOrder) {
    std::istringstream in("frame,time,mouthSmileLeft,jawOpen,neutral\n"
                          "0,0.000,0.25,1,0\n"
                          "\n"
                          "1, 0.033 ,0,0.5,1\n");
    auto reader = WeightCsvReader::open(in, "labels.csv");
    ASSERT_TRUE(reader) << reader.error().message;
    EXPECT_EQ(reader->missingShapes().size(), rig::kShapeCount - 2);
    auto first = reader->next();
    ASSERT_TRUE(first && first->has_value());
    EXPECT_EQ((*first)->frame, 0);
    EXPECT_FLOAT_EQ((*first)->weights[*rig::indexOf("jawOpen")], 1.0f);
    EXPECT_FLOAT_EQ((*first)->weights[*rig::indexOf("mouthSmileLeft")], 0.25f);
    EXPECT_FALSE((*first)->neutral);
    auto second = reader->next();
    ASSERT_TRUE(second && second->has_value());
    EXPECT_DOUBLE_EQ((*second)->time, 0.033);
    EXPECT_TRUE((*second)->neutral);
    auto end = reader->next();
    ASSERT_TRUE(end);
    EXPECT_FALSE(end->has_value());
}

TEST(WeightCsv, BadFilesSayWhatIsWrongAndWhere) {
    auto message = [](const std::string& text) {
        std::istringstream in(text);
        auto reader = WeightCsvReader::open(in, "labels.csv");
        if (!reader) {
            return reader.error().message;
        }
        auto row = reader->next();
        return row ? std::string("(no error)") : row.error().message;
    };
    EXPECT_NE(message("").find("labels.csv is empty"), std::string::npos);
    EXPECT_NE(message("time,frame,jawOpen\n").find("must start with 'frame,time,'"), std::string::npos);
    EXPECT_NE(message("frame,time,jawOpne\n").find("'jawOpne', which is not a rig shape"), std::string::npos);
    EXPECT_NE(message("frame,time,jawOpen,jawOpen\n").find("two columns"), std::string::npos);
    EXPECT_NE(message("frame,time,jawOpen\n0,0\n").find("line 2: 2 values"), std::string::npos);
    EXPECT_NE(message("frame,time,jawOpen\n0,0,wide\n").find("line 2, column 3: 'wide' is not a number"),
              std::string::npos);
    EXPECT_FALSE(readWeightCsv("/nonexistent/labels.csv"));
}

} // namespace
} // namespace vkface::renderer
