// `vkface view --listen` end to end: the vkface program, headless (--no-window), listens on a free loopback
// port; we send it hostile datagrams and then the weights stream until it has drawn its frames, and read
// its counts and its last frame. The program runs with the validation layer on; any message fails the test.
#include "renderer/image_io.hpp"
#include "stream/raw_udp.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <fcntl.h>
#include <fstream>
#include <regex>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <zlib.h>

extern char** environ;

namespace vkface::stream {
namespace {

using std::chrono::milliseconds;

std::string readAll(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Starts the vkface program with `args`, its output in the files `out` and `err`; its pid, or -1.
pid_t startVkface(std::vector<std::string> args, const std::filesystem::path& out, const std::filesystem::path& err) {
    const std::string program = VKFACE_PROGRAM;
    args.insert(args.begin(), {program, "--validation"});
    std::vector<char*> argv;
    for (std::string& a : args) {
        argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    return rc == 0 ? pid : -1;
}

// One frame from `vkface render` with the shapes given (NAME=W): what the view must have drawn.
renderer::Image renderReference(const testing::TempDir& dir, const std::string& shapes) {
    const std::filesystem::path png = dir / "reference.png";
    const pid_t pid = startVkface({"render", "--width", "96", "--height", "72", "-o", png.string(), "--shape", shapes},
                                  dir / "render.txt", dir / "render.err");
    int status = 0;
    EXPECT_GT(pid, 0);
    EXPECT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << readAll(dir / "render.err");
    auto image = renderer::readPng(png, 3);
    EXPECT_TRUE(image.ok());
    return image.ok() ? *image : renderer::Image{};
}

TEST(ViewListen, RendersTheStreamAndCountsWhatItDropped) {
    testing::TempDir dir;
    const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt", png = dir / "last.png";
    const pid_t pid = startVkface({"view", "--listen", "127.0.0.1:0", "--no-window", "--frames", "12", "--width", "96",
                                   "--height", "72", "--out", png.string()},
                                  out, err);
    ASSERT_GT(pid, 0) << VKFACE_PROGRAM;

    // The port it chose, from its first line.
    const std::regex listening(R"(listening on 127\.0\.0\.1:(\d+))");
    std::smatch match;
    std::uint16_t port = 0;
    int status = 0;
    bool exited = false;
    for (int i = 0; i < 3000 && port == 0 && !exited; ++i) {
        const std::string text = readAll(out);
        if (std::regex_search(text, match, listening)) {
            port = static_cast<std::uint16_t>(std::stoi(match[1]));
        }
        exited = ::waitpid(pid, &status, WNOHANG) == pid;
        std::this_thread::sleep_for(milliseconds(10));
    }
    ASSERT_NE(port, 0) << readAll(out) << readAll(err);

    // Five hostile datagrams first: a short one, a bad magic, a bad checksum, a NaN weight, an old sequence.
    auto raw = UdpSocket::connectTo({"127.0.0.1", port});
    ASSERT_TRUE(raw.ok());
    RawFrame frame;
    frame.senderId = 77;
    frame.sequence = 1000;
    frame.time = 1.0;
    frame.weights.fill(0.0f);
    frame.weights[rig::indexOf("jawOpen").value()] = 1.0f;
    RawPacket packet = encodeRawPacket(frame);
    raw->send(std::span(packet).first(100));
    RawPacket bad = packet;
    bad[0] = 'X';
    raw->send(bad);
    bad = packet;
    bad[40] ^= 4;
    raw->send(bad);
    bad = packet;
    bad[32] = 0x00, bad[33] = 0x00, bad[34] = 0xc0, bad[35] = 0x7f; // a NaN weight, with a valid checksum
    const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), bad.data(), kRawPacketBytes - 4));
    for (int i = 0; i < 4; ++i) {
        bad[kRawPacketBytes - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    }
    raw->send(bad);
    raw->send(packet); // accepted: sender 77, sequence 1000
    frame.sequence = 999;
    raw->send(encodeRawPacket(frame)); // replayed

    // Then the stream, until the program has drawn its frames and exited.
    for (std::uint64_t k = 1; k < 6000 && !exited; ++k) {
        frame.sequence = 1000 + k;
        frame.time = 1.0 + double(k) / 60.0;
        raw->send(encodeRawPacket(frame));
        std::this_thread::sleep_for(milliseconds(5));
        exited = ::waitpid(pid, &status, WNOHANG) == pid;
    }
    if (!exited) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
    }
    const std::string text = readAll(out), errors = readAll(err);
    ASSERT_TRUE(exited) << "vkface view did not stop after 12 frames\n" << text << errors;
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text << errors;
    EXPECT_EQ(errors.find("vkface: validation"), std::string::npos) << errors;

    EXPECT_NE(text.find("rendered 12 frames"), std::string::npos) << text;
    const std::regex summary(R"(accepted (\d+), dropped 5 \(size 1, magic 1, checksum 1, weight 1, replayed 1\))");
    ASSERT_TRUE(std::regex_search(text, match, summary)) << text;
    EXPECT_GE(std::stoi(match[1].str()), 12);
    EXPECT_NE(text.find("from sender 0000004d"), std::string::npos) << text;

    auto image = renderer::readPng(png, 3);
    ASSERT_TRUE(image.ok()) << image.error().message;
    ASSERT_EQ(image->width, 96u);
    ASSERT_EQ(image->height, 72u);
    // The open jaw that was streamed, not the neutral face.
    const renderer::Image open = renderReference(dir, "jawOpen=1"), neutral = renderReference(dir, "jawOpen=0");
    ASSERT_EQ(open.width, 96u);
    EXPECT_LT(renderer::compareImages(*image, open, 8).fractionOver, 0.001);
    EXPECT_GT(renderer::compareImages(*image, neutral, 8).fractionOver, 0.01);
}

} // namespace
} // namespace vkface::stream
