// Writing an image whole or not at all (core/image_file.hpp).
#include "core/image_file.hpp"

#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace vkface {
namespace {

cv::Mat gradient(int width, int height) {
    cv::Mat image(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x * 7), static_cast<uchar>(y * 5), 200);
        }
    }
    return image;
}

// The image arrives whole, in the format the extension names, and replaces an older file of that name.
TEST(WriteImageFile, WritesThePixelsAndReplacesTheOldFile) {
    testing::TempDir dir;
    const auto path = dir / "frame.png";
    ASSERT_TRUE(writeImageFile(path, gradient(5, 3)));
    const cv::Mat image = gradient(31, 17);
    auto written = writeImageFile(path, image);
    ASSERT_TRUE(written) << written.error().message;
    const cv::Mat back = cv::imread(path.string(), cv::IMREAD_COLOR);
    ASSERT_EQ(back.cols, 31);
    ASSERT_EQ(back.rows, 17);
    EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0) << "PNG is lossless";
}

// A file OpenCV cannot write (an extension that names no image format) is an error that names the path, and the
// file written before stays as it was, with no temporary file beside it.
TEST(WriteImageFile, AFailedWriteNamesThePathAndKeepsTheOldFile) {
    testing::TempDir dir;
    const auto good = dir / "plot.png";
    ASSERT_TRUE(writeImageFile(good, gradient(4, 4)));
    const auto bad = dir / "plot.notanimage";
    auto written = writeImageFile(bad, gradient(4, 4));
    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find("could not write the image " + bad.string()), std::string::npos)
        << written.error().message;
    EXPECT_FALSE(std::filesystem::exists(bad));
    EXPECT_EQ(cv::imread(good.string()).cols, 4);
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) {
        ++files;
    }
    EXPECT_EQ(files, 1u) << "a temporary file was left";
}

} // namespace
} // namespace vkface
