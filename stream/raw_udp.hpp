// The raw weights stream (raw_packet.hpp has the format): a sender for `vkface run` and a listener for
// `vkface view --listen`, on another machine or the same one.
//
//   VKFACE_ASSIGN(auto sender, stream::RawUdpSender::create({.to = {"127.0.0.1", stream::kDefaultRawPort}}));
//   sender.send(weights, seconds);                       // never blocks; nobody listening is fine
//
//   VKFACE_ASSIGN(auto listener, stream::RawUdpListener::create({}));   // 127.0.0.1, a free port
//   if (std::optional<stream::RawFrame> f = listener.poll()) { ... f->weights ... }
//   fmt::print("{}\n", listener.stats().describe());
//
// The listener binds to loopback unless told otherwise: nothing on the network can reach it by default.
// Each is used from one thread at a time.
#pragma once

#include "stream/raw_packet.hpp"
#include "stream/udp_socket.hpp"

#include <optional>

namespace vkface::stream {

struct RawSenderOptions {
    Endpoint to{"127.0.0.1", kDefaultRawPort};
};

struct SendStats {
    std::uint64_t sent = 0;      // datagrams handed to the system
    std::uint64_t unsent = 0;    // dropped at our end: nobody listening, or the socket's buffer full
    std::uint64_t sanitized = 0; // weights sent as 0 (NaN) or clamped into [0, 1] (raw) / values not sent (OSC)
};

class RawUdpSender {
public:
    static Result<RawUdpSender> create(const RawSenderOptions& options);

    // One packet with the next sequence number. `time`: seconds on the caller's steady clock (a NaN or
    // infinite time is sent as 0). Weights outside [0, 1] are clamped, a NaN is sent as 0, each counted in
    // stats().sanitized, so that a listener never has to drop our own packets.
    void send(std::span<const float, rig::kShapeCount> weights, double time);

    const SendStats& stats() const { return stats_; }
    std::uint32_t senderId() const { return senderId_; }
    std::uint64_t nextSequence() const { return sequence_; }

private:
    UdpSocket socket_;
    std::uint32_t senderId_ = 0;
    std::uint64_t sequence_ = 0;
    SendStats stats_;
};

struct RawListenerOptions {
    Endpoint bind{"127.0.0.1", kDefaultRawPort}; // port 0: a free port (see port())
    // How long the followed sender must be silent before another sender's packets are accepted.
    std::chrono::milliseconds switchAfter{1000};
};

class RawUdpListener {
public:
    static Result<RawUdpListener> create(const RawListenerOptions& options);

    // Drains every waiting datagram without waiting; the newest accepted frame among them, if any.
    std::optional<RawFrame> poll();
    // Waits up to `timeout` for a datagram, then drains as poll() does.
    std::optional<RawFrame> wait(std::chrono::milliseconds timeout);

    const RawStats& stats() const { return filter_.stats(); }
    std::uint16_t port() const { return socket_.localPort(); }
    const Endpoint& endpoint() const { return endpoint_; } // with the port actually bound

private:
    UdpSocket socket_;
    Endpoint endpoint_;
    RawPacketFilter filter_;
};

} // namespace vkface::stream
