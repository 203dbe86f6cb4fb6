// liblo's oscdump (Debian liblo-tools), an OSC receiver nobody here wrote, on a free port with its output in a
// file, for the tests of what vkface sends over OSC (tests/stream, tests/live). oscdump can only bind to all
// interfaces (liblo takes a host in its URL for a multicast group), but the tests send only to 127.0.0.1.
// The program is $VKFACE_OSCDUMP, else oscdump on the PATH.
#pragma once

#include "stream/osc_sender.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace vkface::testing {

class OscDump {
public:
    explicit OscDump(const std::filesystem::path& out)
        : out_(out) {
        const char* program = std::getenv("VKFACE_OSCDUMP");
        const std::string oscdump = program ? program : "oscdump";
        for (int attempt = 0; attempt < 5 && pid_ <= 0; ++attempt) {
            {
                // A port that is free now; oscdump takes it a moment later (retried if someone else did).
                auto probe = stream::UdpSocket::bindTo({"127.0.0.1", 0});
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
        stream::OscMapping mapping;
        mapping.shapes[0] = {stream::OscTarget{marker}};
        auto sender = stream::OscSender::create({"127.0.0.1", port_}, mapping);
        if (!sender.ok()) {
            return false;
        }
        const std::array<float, rig::kShapeCount> zero{};
        for (int i = 0; i < 500; ++i) {
            sender->send(zero, 0.0);
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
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

    // Every value printed for `address`, in the order received.
    std::vector<float> series(const std::string& address) const {
        std::vector<float> out;
        std::istringstream lines(text());
        std::string line;
        while (std::getline(lines, line)) {
            std::istringstream fields(line);
            std::string time, name, types;
            float value = 0;
            if (fields >> time >> name >> types >> value && types == "f" && name == address) {
                out.push_back(value);
            }
        }
        return out;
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

} // namespace vkface::testing
