// The OSC streams as an OSC implementation nobody here wrote receives them: liblo's oscdump (Debian
// liblo-tools) listens on a free port and prints what arrives; we check addresses and values. oscdump can
// only bind to all interfaces (liblo takes a host in its URL for a multicast group), but we send only to
// 127.0.0.1.
#include "stream/osc_sender.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace vkface::stream {
namespace {

using std::chrono::milliseconds;

std::size_t shape(std::string_view name) {
    const auto i = rig::indexOf(name);
    EXPECT_TRUE(i.has_value()) << name;
    return i.value_or(0);
}

// A weight vector whose entries all differ: shape i has (i + 1) / 64.
std::array<float, rig::kShapeCount> knownWeights() {
    std::array<float, rig::kShapeCount> w{};
    for (std::size_t i = 0; i < w.size(); ++i) {
        w[i] = static_cast<float>(i + 1) / 64.0f;
    }
    return w;
}

// oscdump on a free port, its output in a file.
class OscDump {
public:
    explicit OscDump(const std::filesystem::path& out)
        : out_(out) {
        const char* program = std::getenv("VKFACE_OSCDUMP");
        const std::string oscdump = program ? program : "oscdump";
        for (int attempt = 0; attempt < 5 && pid_ <= 0; ++attempt) {
            {
                // A port that is free now; oscdump takes it a moment later (retried if someone else did).
                auto probe = UdpSocket::bindTo({"127.0.0.1", 0});
                EXPECT_TRUE(probe.ok());
                port_ = probe->localPort();
            }
            posix_spawn_file_actions_t actions;
            posix_spawn_file_actions_init(&actions);
            posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            posix_spawn_file_actions_addopen(&actions, 2, (out.string() + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                             0644);
            const std::string portText = std::to_string(port_);
            char* argv[] = {const_cast<char*>(oscdump.c_str()), const_cast<char*>("-L"),
                            const_cast<char*>(portText.c_str()), nullptr};
            pid_t pid = 0;
            const int rc = posix_spawnp(&pid, oscdump.c_str(), &actions, nullptr, argv, environ);
            posix_spawn_file_actions_destroy(&actions);
            EXPECT_EQ(rc, 0) << "cannot start " << oscdump << " (Debian package liblo-tools)";
            if (rc != 0) {
                return;
            }
            pid_ = pid;
            if (!ready()) {
                stop();
            }
        }
    }
    ~OscDump() { stop(); }

    std::uint16_t port() const { return port_; }
    bool running() const { return pid_ > 0; }

    // Sends a marker until oscdump prints it: then everything sent before the marker has been printed too
    // (one socket, one reader, in order on loopback).
    bool sync(const std::string& marker) {
        OscMapping mapping;
        mapping.shapes[0] = {OscTarget{marker}};
        auto sender = OscSender::create({"127.0.0.1", port_}, mapping);
        if (!sender.ok()) {
            return false;
        }
        const std::array<float, rig::kShapeCount> zero{};
        for (int i = 0; i < 250; ++i) {
            sender->send(zero, 0.0);
            std::this_thread::sleep_for(milliseconds(20));
            if (text().find(marker) != std::string::npos) {
                return true;
            }
        }
        return false;
    }

    std::string text() const {
        std::ifstream in(out_);
        std::stringstream s;
        s << in.rdbuf();
        return s.str();
    }

    // address -> the last value printed for it ("<time> <address> f <value>" per line).
    std::map<std::string, float> values() const {
        std::map<std::string, float> v;
        std::istringstream lines(text());
        std::string line;
        while (std::getline(lines, line)) {
            std::istringstream fields(line);
            std::string time, address, types;
            float value = 0;
            if (fields >> time >> address >> types >> value && types == "f") {
                v[address] = value;
            }
        }
        return v;
    }

private:
    bool ready() { return sync("/vkface/ready"); }

    void stop() {
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            int status = 0;
            ::waitpid(pid_, &status, 0);
            pid_ = -1;
        }
    }

    std::filesystem::path out_;
    std::uint16_t port_ = 0;
    pid_t pid_ = -1;
};

class OscStream : public ::testing::Test {
protected:
    testing::TempDir dir_;
};

TEST_F(OscStream, OscdumpReceivesBabbleAndVrchatForms) {
    OscDump dump(dir_.path() / "oscdump.txt");
    ASSERT_TRUE(dump.running()) << dump.text();
    const std::array<float, rig::kShapeCount> w = knownWeights();

    auto babble = OscSender::create({.scheme = OscScheme::Babble, .to = {"127.0.0.1", dump.port()}});
    ASSERT_TRUE(babble.ok()) << babble.error().message;
    auto vrchat = OscSender::create({.scheme = OscScheme::VrchatV2, .to = {"127.0.0.1", dump.port()}});
    ASSERT_TRUE(vrchat.ok()) << vrchat.error().message;
    babble->send(w, 1.0);
    vrchat->send(w, 1.0);
    ASSERT_TRUE(dump.sync("/vkface/end"));
    const std::map<std::string, float> got = dump.values();

    auto expectValue = [&](const std::string& address, float value) {
        const auto it = got.find(address);
        ASSERT_NE(it, got.end()) << address << " was not received";
        EXPECT_NEAR(it->second, value, 1e-6) << address; // oscdump prints 6 decimals
    };
    // Babble's names: ARKit's where it has the shape, the splits, the tongue, the lids as openness.
    expectValue("/jawOpen", w[shape("jawOpen")]);
    expectValue("/mouthFunnel", w[shape("mouthFunnel")]);
    expectValue("/mouthSmileLeft", w[shape("mouthSmileLeft")]);
    expectValue("/tongueOut", w[shape("tongueOut")]);
    expectValue("/tongueSquish", w[shape("tongueBack")]);
    expectValue("/cheekPuffLeft", w[shape("cheekPuff")]);
    expectValue("/cheekPuffRight", w[shape("cheekPuff")]);
    expectValue("/cheekSuckLeft", w[shape("cheekSuck")]);
    expectValue("/cheekSuckRight", w[shape("cheekSuck")]);
    expectValue("/LeftEyeLid", 1.0f - w[shape("eyeBlinkLeft")]);
    expectValue("/RightEyeLid", 1.0f - w[shape("eyeBlinkRight")]);
    // VRChat's v2 parameters: every Unified name of a shape.
    expectValue("/avatar/parameters/v2/JawOpen", w[shape("jawOpen")]);
    for (const char* lip : {"LipFunnelUpperLeft", "LipFunnelUpperRight", "LipFunnelLowerLeft", "LipFunnelLowerRight"}) {
        expectValue(std::string("/avatar/parameters/v2/") + lip, w[shape("mouthFunnel")]);
    }
    expectValue("/avatar/parameters/v2/MouthCornerPullLeft", w[shape("mouthSmileLeft")]);
    expectValue("/avatar/parameters/v2/BrowInnerUpRight", w[shape("browInnerUp")]);
    expectValue("/avatar/parameters/v2/EyeClosedLeft", w[shape("eyeBlinkLeft")]);
    expectValue("/avatar/parameters/v2/TongueSquish", w[shape("tongueBack")]);

    // Nothing else, and every address of both mappings, once each.
    std::size_t babbleCount = 0, vrchatCount = 0;
    for (const auto& [address, value] : got) {
        if (address.starts_with("/vkface/")) {
            continue;
        }
        (address.starts_with("/avatar/parameters/v2/") ? vrchatCount : babbleCount) += 1;
        EXPECT_TRUE(address.starts_with("/avatar/parameters/v2/") || address.find('/', 1) == std::string::npos)
            << address;
    }
    EXPECT_EQ(babbleCount, babble->mapping().addressCount());
    EXPECT_EQ(vrchatCount, vrchat->mapping().addressCount());
    EXPECT_EQ(babble->stats().sent, babble->mapping().addressCount());
    EXPECT_EQ(got.count("/visemeAA"), 0u);
}

TEST_F(OscStream, AMappingFileRenamesScalesAndDisables) {
    const std::filesystem::path file = dir_.path() / "mapping.json";
    std::ofstream(file) << R"({"shapes": {
        "jawOpen": {"address": "/custom/jaw", "scale": 2, "offset": -0.5},
        "mouthFunnel": null,
        "visemeAA": ["/viseme/aa", "/viseme/ah"]}})";
    OscDump dump(dir_.path() / "oscdump.txt");
    ASSERT_TRUE(dump.running());
    auto sender = OscSender::create(
        {.scheme = OscScheme::Babble, .to = {"127.0.0.1", dump.port()}, .mappingFile = file.string()});
    ASSERT_TRUE(sender.ok()) << sender.error().message;
    const std::array<float, rig::kShapeCount> w = knownWeights();
    sender->send(w, 0.0);
    ASSERT_TRUE(dump.sync("/vkface/end"));
    const std::map<std::string, float> got = dump.values();
    ASSERT_EQ(got.count("/custom/jaw"), 1u);
    EXPECT_NEAR(got.at("/custom/jaw"), 2.0f * w[shape("jawOpen")] - 0.5f, 1e-6);
    EXPECT_EQ(got.count("/jawOpen"), 0u);
    EXPECT_EQ(got.count("/mouthFunnel"), 0u);
    EXPECT_NEAR(got.at("/viseme/aa"), w[shape("visemeAA")], 1e-6);
    EXPECT_NEAR(got.at("/viseme/ah"), w[shape("visemeAA")], 1e-6);
    EXPECT_NEAR(got.at("/mouthPucker"), w[shape("mouthPucker")], 1e-6); // the defaults stay
}

TEST(OscSender, SendingWhereNobodyListensIsHarmless) {
    std::uint16_t port = 0;
    {
        auto probe = UdpSocket::bindTo({"127.0.0.1", 0});
        ASSERT_TRUE(probe.ok());
        port = probe->localPort();
    }
    auto sender = OscSender::create({.scheme = OscScheme::VrchatV2, .to = {"127.0.0.1", port}});
    ASSERT_TRUE(sender.ok());
    const std::array<float, rig::kShapeCount> w = knownWeights();
    for (int k = 0; k < 200; ++k) {
        sender->send(w, k);
    }
    EXPECT_EQ(sender->stats().sent + sender->stats().unsent, 200 * sender->mapping().addressCount());
}

} // namespace
} // namespace vkface::stream
