// The OSC streams as an OSC implementation nobody here wrote receives them: liblo's oscdump (Debian
// liblo-tools) listens on a free port and prints what arrives; we check addresses and values. oscdump can
// only bind to all interfaces (liblo takes a host in its URL for a multicast group), but we send only to
// 127.0.0.1.
#include "stream/osc_sender.hpp"
#include "tests/stream/osc_dump.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

namespace vkface::stream {
namespace {

using testing::OscDump;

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
