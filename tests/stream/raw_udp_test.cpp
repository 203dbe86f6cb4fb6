// The raw stream over loopback: sender to listener, values and sequences, hostile datagrams, and sending
// where nobody listens.
#include "stream/raw_udp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace vkface::stream {
namespace {

using std::chrono::milliseconds;

std::array<float, rig::kShapeCount> ramp(float scale) {
    std::array<float, rig::kShapeCount> w{};
    for (std::size_t i = 0; i < w.size(); ++i) {
        w[i] = scale * static_cast<float>(i) / static_cast<float>(w.size());
    }
    return w;
}

RawUdpListener freeListener(milliseconds switchAfter = milliseconds(1000)) {
    auto listener = RawUdpListener::create({.bind = {"127.0.0.1", 0}, .switchAfter = switchAfter});
    EXPECT_TRUE(listener.ok()) << listener.error().message;
    return std::move(listener).value();
}

// Waits until `n` frames were accepted (or a few seconds pass); the newest.
std::optional<RawFrame> receiveFrames(RawUdpListener& listener, std::uint64_t n) {
    std::optional<RawFrame> newest;
    for (int i = 0; i < 300 && listener.stats().accepted + listener.stats().droppedTotal() < n; ++i) {
        if (auto f = listener.wait(milliseconds(10))) {
            newest = f;
        }
    }
    return newest;
}

TEST(RawUdp, ListenerBindsToLoopbackByDefault) {
    RawListenerOptions defaults;
    EXPECT_EQ(defaults.bind.host, "127.0.0.1");
    RawUdpListener listener = freeListener();
    EXPECT_EQ(listener.endpoint().host, "127.0.0.1");
    EXPECT_NE(listener.port(), 0);
}

TEST(RawUdp, WeightsArriveUnchangedWithTheirSequence) {
    RawUdpListener listener = freeListener();
    auto sender = RawUdpSender::create({.to = {"127.0.0.1", listener.port()}});
    ASSERT_TRUE(sender.ok()) << sender.error().message;
    for (int k = 0; k < 10; ++k) {
        sender->send(ramp(1.0f - 0.05f * float(k)), 0.5 + k);
    }
    receiveFrames(listener, 10);
    EXPECT_EQ(listener.stats().accepted, 10u) << listener.stats().describe();
    EXPECT_EQ(listener.stats().missed, 0u);

    sender->send(ramp(0.5f), 42.0);
    const std::optional<RawFrame> last = receiveFrames(listener, 11);
    ASSERT_TRUE(last.has_value()) << listener.stats().describe();
    EXPECT_EQ(last->weights, ramp(0.5f));
    EXPECT_EQ(last->time, 42.0);
    EXPECT_EQ(last->sequence, 10u);
    EXPECT_EQ(last->senderId, sender->senderId());
    EXPECT_EQ(sender->stats().sent, 11u);
}

TEST(RawUdp, TheSenderMakesBadWeightsValid) {
    RawUdpListener listener = freeListener();
    auto sender = RawUdpSender::create({.to = {"127.0.0.1", listener.port()}});
    ASSERT_TRUE(sender.ok());
    std::array<float, rig::kShapeCount> w = ramp(1.0f);
    w[0] = std::numeric_limits<float>::quiet_NaN();
    w[1] = -0.5f;
    w[2] = 7.0f;
    sender->send(w, std::numeric_limits<double>::infinity());
    const std::optional<RawFrame> f = receiveFrames(listener, 1);
    ASSERT_TRUE(f.has_value()) << listener.stats().describe();
    EXPECT_EQ(f->weights[0], 0.0f);
    EXPECT_EQ(f->weights[1], 0.0f);
    EXPECT_EQ(f->weights[2], 1.0f);
    EXPECT_EQ(f->time, 0.0);
    EXPECT_EQ(sender->stats().sanitized, 3u);
}

TEST(RawUdp, HostileDatagramsAreDroppedAndCounted) {
    RawUdpListener listener = freeListener();
    auto raw = UdpSocket::connectTo({"127.0.0.1", listener.port()});
    ASSERT_TRUE(raw.ok());
    auto sender = RawUdpSender::create({.to = {"127.0.0.1", listener.port()}});
    ASSERT_TRUE(sender.ok());
    sender->send(ramp(1.0f), 1.0);
    ASSERT_TRUE(receiveFrames(listener, 1).has_value());

    std::mt19937 rng(9);
    std::vector<std::uint8_t> bytes;
    const std::size_t sizes[] = {0, 1, 4, 263, 264, 265, 528, 529, 4000};
    std::uint64_t sent = 0;
    for (int round = 0; round < 20; ++round) {
        for (std::size_t size : sizes) {
            bytes.resize(size);
            for (auto& b : bytes) {
                b = static_cast<std::uint8_t>(rng());
            }
            sent += raw->send(bytes) ? 1 : 0;
        }
        listener.poll(); // keep the socket's buffer from filling up
    }
    // A replay of a packet already accepted, and another sender's packet while ours is live.
    RawFrame replay;
    replay.senderId = sender->senderId();
    replay.sequence = 0;
    sent += raw->send(encodeRawPacket(replay)) ? 1 : 0;
    replay.senderId ^= 1;
    replay.sequence = 5;
    sent += raw->send(encodeRawPacket(replay)) ? 1 : 0;
    sender->send(ramp(0.25f), 2.0);
    ++sent;

    receiveFrames(listener, 1 + sent);
    const RawStats& s = listener.stats();
    EXPECT_EQ(s.received, 1 + sent) << s.describe();
    EXPECT_EQ(s.accepted, 2u) << s.describe();
    EXPECT_EQ(s.droppedFor(RawDrop::Replayed), 1u);
    EXPECT_EQ(s.droppedFor(RawDrop::OtherSender), 1u);
    EXPECT_EQ(s.droppedTotal(), sent - 1);
}

TEST(RawUdp, SendingWhereNobodyListensNeitherFailsNorBlocks) {
    std::uint16_t port = 0;
    {
        RawUdpListener gone = freeListener(); // a port that was free a moment ago, and is closed again
        port = gone.port();
    }
    auto sender = RawUdpSender::create({.to = {"127.0.0.1", port}});
    ASSERT_TRUE(sender.ok()) << sender.error().message;
    for (int k = 0; k < 2000; ++k) {
        sender->send(ramp(1.0f), k);
    }
    EXPECT_EQ(sender->stats().sent + sender->stats().unsent, 2000u);
    EXPECT_EQ(sender->nextSequence(), 2000u);
}

TEST(Endpoint, ParsesAddressAndPort) {
    auto a = parseEndpoint("9870");
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(a->host, "127.0.0.1");
    EXPECT_EQ(a->port, 9870);
    auto b = parseEndpoint("0.0.0.0:1234");
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(b->host, "0.0.0.0");
    EXPECT_EQ(b->port, 1234);
    for (const char* bad : {"", ":80", "host:", "65536", "12x", "-1"}) {
        auto e = parseEndpoint(bad);
        ASSERT_FALSE(e.ok()) << bad;
        EXPECT_NE(e.error().message.find("PORT"), std::string::npos) << e.error().message;
    }
}

} // namespace
} // namespace vkface::stream
