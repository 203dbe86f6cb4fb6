// UDP endpoints and a non-blocking IPv4 UDP socket, the transport under every sender and listener here.
//
// Sending never blocks and never fails loudly: where nobody listens (ECONNREFUSED from an earlier ICMP
// reply) or the socket's buffer is full (EAGAIN), the datagram is dropped and send() returns false, so that
// a live pipeline never waits on the network. One thread at a time per socket.
#pragma once

#include "core/result.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace vkface::stream {

struct Endpoint {
    std::string host = "127.0.0.1"; // a numeric IPv4 address or a name that resolves to one ("localhost")
    std::uint16_t port = 0;         // 0 when binding: the system picks a free port

    std::string describe() const; // "127.0.0.1:9000"
};

// Parses "[ADDR:]PORT" (ADDR defaulting to `defaultHost`); an error says what was wrong with the text.
Result<Endpoint> parseEndpoint(std::string_view text, std::string_view defaultHost = "127.0.0.1");

class UdpSocket {
public:
    // A socket that sends to `to` (resolved once, here).
    static Result<UdpSocket> connectTo(const Endpoint& to);
    // A socket bound to `at` for receiving (port 0: a free port, see localPort()).
    static Result<UdpSocket> bindTo(const Endpoint& at);

    UdpSocket() = default;
    UdpSocket(UdpSocket&& other) noexcept;
    UdpSocket& operator=(UdpSocket&& other) noexcept;
    UdpSocket(const UdpSocket&) = delete;
    UdpSocket& operator=(const UdpSocket&) = delete;
    ~UdpSocket();

    // One datagram to the connected endpoint; false when it was dropped (nobody listening, buffer full).
    bool send(std::span<const std::uint8_t> bytes);
    // The next waiting datagram into `buffer`, without waiting: its full size (which may exceed the buffer's,
    // the rest being cut off), or nothing when none is waiting.
    std::optional<std::size_t> receive(std::span<std::uint8_t> buffer);
    // Waits up to `timeout` for a datagram to arrive; true when one is waiting.
    bool waitReadable(std::chrono::milliseconds timeout);

    std::uint16_t localPort() const;
    bool valid() const { return fd_ >= 0; }

private:
    explicit UdpSocket(int fd)
        : fd_(fd) {}
    int fd_ = -1;
};

} // namespace vkface::stream
