// The vkface command line. Each subcommand lives in its own file and registers itself with one line,
// VKFACE_COMMAND(name, setup), where an underscore in the name stands for the command's hyphen; main() adds
// every registered subcommand to the CLI11 app, in name order.
//
//   void setupBench(CLI::App& cmd, GlobalOptions& global) { cmd.description(...); cmd.callback(...); }
//   VKFACE_COMMAND(bench, setupBench);                  // vkface bench
//   VKFACE_COMMAND(bench_capture, setupBenchCapture);   // vkface bench-capture
#pragma once

#include "engine/device.hpp"

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

namespace vkface::tools {

struct GlobalOptions {
    std::string device;
    bool validation = false;
    // --verbose: more of what a command does (OpenCV's own log lines, per-stage timings, every tuning
    // candidate), on stderr. Progress lines are drawn on a terminal either way, and never when stderr is
    // redirected.
    bool verbose = false;
};

using CommandSetup = void (*)(CLI::App& command, GlobalOptions& global);

struct CommandRegistration {
    // `identifier`: the command's name with '_' for '-'.
    CommandRegistration(const char* identifier, CommandSetup setup);
};

// Adds every registered subcommand to `app`.
void addRegisteredCommands(CLI::App& app, GlobalOptions& global);

// Creates the application's device context from the global options; prints the error and returns null
// (with exit code 1 set) on failure.
std::unique_ptr<DeviceContext> openDevice(const GlobalOptions& global, DeviceOptions options = {});

// The status of a command that failed at run time (main.cpp lists them all).
constexpr int kRunTimeError = 1;

// The exit code the subcommand's callback set: 0 unless it failed.
int exitCode();
void setExitCode(int code);
// Prints "vkface: error: <message>" to stderr and sets exit code 1.
void fail(const std::string& message);

} // namespace vkface::tools

#define VKFACE_COMMAND(name, setup) static const ::vkface::tools::CommandRegistration vkfaceCommand_##name(#name, setup)
