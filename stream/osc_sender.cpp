#include "stream/osc_sender.hpp"

#include <fmt/format.h>
#include <lo/lo.h>

#include <bit>
#include <cmath>
#include <cstdlib>

namespace vkface::stream {

namespace {

// The OSC message `address ,f 0.0` as liblo encodes it.
Result<std::vector<std::uint8_t>> encodeFloatMessage(const std::string& address) {
    lo_message message = lo_message_new();
    if (!message || lo_message_add_float(message, 0.0f) != 0) {
        if (message) {
            lo_message_free(message);
        }
        return makeError("liblo cannot create an OSC message (out of memory?)");
    }
    std::size_t size = 0;
    void* data = lo_message_serialise(message, address.c_str(), nullptr, &size);
    lo_message_free(message);
    if (!data || size < 4) {
        std::free(data);
        return makeError(fmt::format("liblo cannot encode an OSC message to {}", address));
    }
    const auto* bytes = static_cast<const std::uint8_t*>(data);
    std::vector<std::uint8_t> out(bytes, bytes + size);
    std::free(data);
    return out;
}

} // namespace

Result<OscSender> OscSender::create(const OscSenderOptions& options) {
    OscMapping mapping = defaultOscMapping(options.scheme);
    if (!options.mappingFile.empty()) {
        VKFACE_ASSIGN(mapping, loadOscMapping(options.mappingFile, std::move(mapping)));
    }
    Endpoint to = options.to;
    if (to.port == 0) {
        to.port = defaultOscPort(options.scheme);
    }
    return create(to, std::move(mapping));
}

Result<OscSender> OscSender::create(const Endpoint& to, OscMapping mapping) {
    OscSender sender;
    VKFACE_ASSIGN(sender.socket_, UdpSocket::connectTo(to));
    sender.endpoint_ = to;
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        for (const OscTarget& target : mapping.shapes[i]) {
            VKFACE_ASSIGN(std::vector<std::uint8_t> bytes, encodeFloatMessage(target.address));
            sender.messages_.push_back({i, target.scale, target.offset, std::move(bytes)});
        }
    }
    sender.mapping_ = std::move(mapping);
    return sender;
}

void OscSender::send(std::span<const float, rig::kShapeCount> weights, double /*time*/) {
    for (Message& m : messages_) {
        const float value = m.scale * weights[m.shape] + m.offset;
        if (!std::isfinite(value)) {
            ++stats_.sanitized;
            continue;
        }
        // OSC floats are big-endian IEEE 754.
        const std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
        std::uint8_t* at = m.bytes.data() + m.bytes.size() - 4;
        at[0] = static_cast<std::uint8_t>(bits >> 24);
        at[1] = static_cast<std::uint8_t>(bits >> 16);
        at[2] = static_cast<std::uint8_t>(bits >> 8);
        at[3] = static_cast<std::uint8_t>(bits);
        if (socket_.send(m.bytes)) {
            ++stats_.sent;
        } else {
            ++stats_.unsent;
        }
    }
}

} // namespace vkface::stream
