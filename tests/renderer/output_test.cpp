// Images and videos written by the renderer, and rig weights read from the dataset's CSV labels.
#include "renderer/image_io.hpp"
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

} // namespace
} // namespace vkface::renderer
