// Sends the rig's weights as OSC over UDP, one message with one float per address (osc_mapping.hpp has
// the addresses). liblo encodes the messages; the datagrams go out on a non-blocking socket, so sending
// where nobody listens is harmless: no error, no wait.
//
//   VKFACE_ASSIGN(auto babble, stream::OscSender::create({.scheme = stream::OscScheme::Babble}));
//   VKFACE_ASSIGN(auto vrchat, stream::OscSender::create({.scheme = stream::OscScheme::VrchatV2}));
//   babble.send(weights, seconds);
//
// Each message is its own datagram, not a bundle: VRCFaceTracking's Babble module reads one message per
// datagram. A NaN or infinite weight is not sent (counted in stats().sanitized). One thread at a time.
#pragma once

#include "stream/osc_mapping.hpp"
#include "stream/raw_udp.hpp"
#include "stream/udp_socket.hpp"

#include <span>

namespace vkface::stream {

struct OscSenderOptions {
    OscScheme scheme = OscScheme::Babble;
    Endpoint to{"127.0.0.1", 0}; // port 0: the scheme's (8888 for Babble, 9000 for VRChat)
    std::string mappingFile;     // optional JSON file changing the scheme's defaults
};

class OscSender {
public:
    static Result<OscSender> create(const OscSenderOptions& options);
    // With a mapping made by the caller.
    static Result<OscSender> create(const Endpoint& to, OscMapping mapping);

    // One message per mapped address. `time` is unused by the OSC forms (their readers take the newest
    // value) and kept so that every sender has the same call.
    void send(std::span<const float, rig::kShapeCount> weights, double time);

    const OscMapping& mapping() const { return mapping_; }
    const Endpoint& endpoint() const { return endpoint_; }
    const SendStats& stats() const { return stats_; }

private:
    // One address's message, encoded once by liblo; send() patches the float, the last 4 bytes.
    struct Message {
        std::size_t shape;
        float scale, offset;
        std::vector<std::uint8_t> bytes;
    };

    Endpoint endpoint_;
    UdpSocket socket_;
    OscMapping mapping_;
    std::vector<Message> messages_;
    SendStats stats_;
};

} // namespace vkface::stream
