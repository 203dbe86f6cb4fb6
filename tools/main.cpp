// Exit statuses, the same for every command: 0 success; 1 a run-time error (a file, a device, a camera: the
// message says what to do); 2 a usage error (an unknown command or flag, a value outside its range); 3 an
// internal error (a bug: please report it with the message).
#include "tools/commands.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>
#include <string_view>

namespace {

constexpr int kUsageError = 2;
constexpr int kInternalError = 3;

// The first word that is neither a global option nor its value, when no command has that name.
const char* unknownCommand(CLI::App& app, int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg(argv[i]);
        if (arg == "--device" || arg == "--") {
            ++i;
        } else if (!arg.starts_with("-")) {
            const auto all = app.get_subcommands([](CLI::App*) { return true; });
            const bool known =
                std::any_of(all.begin(), all.end(), [&](const CLI::App* sub) { return sub->check_name(argv[i]); });
            return known ? nullptr : argv[i];
        }
    }
    return nullptr;
}

bool hasVerbose(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::string_view(argv[i]) == "--") {
            return false;
        }
        if (std::string_view(argv[i]) == "--verbose") {
            return true;
        }
    }
    return false;
}

} // namespace

int main(int argc, char** argv) {
    // OpenCV's own warnings and info lines (its video backends, its plugin loader) are not vkface's messages;
    // --verbose or OPENCV_LOG_LEVEL set by the user (INFO, DEBUG) brings them back. OpenCV reads it at its first
    // log line, which may come before the command line is parsed, hence the early look for --verbose.
    ::setenv("OPENCV_LOG_LEVEL", hasVerbose(argc, argv) ? "INFO" : "ERROR", /*overwrite=*/0);
    CLI::App app{"vkface: real-time facial animation for VR headsets, on a Vulkan compute engine"};
    app.footer("Conventions: -o/--out names a command's output; relative paths are from the current folder; an "
               "output whose folder does not exist is refused; outputs replace an existing file only when complete. "
               "Long work shows a progress line on a terminal (none when stderr is redirected); --verbose, before or "
               "after the command, shows more: OpenCV's own log lines (or OPENCV_LOG_LEVEL=INFO), per-stage timings, "
               "every tuning candidate.\n"
               "Exit status: 0 success, 1 run-time error (a file, a device: the message says what to do), 2 usage "
               "error (an unknown command or flag, a value outside its range), 3 internal error (a bug: please "
               "report it).");
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("vkface ") + VKFACE_VERSION);
    vkface::tools::GlobalOptions global;
    app.add_option("--device", global.device, "Vulkan device: an index or part of its name (or VKFACE_DEVICE)");
    app.add_flag("--validation", global.validation, "Enable the Khronos validation layer (or VKFACE_VALIDATION=1)");
    app.add_flag("--verbose", global.verbose,
                 "Show more: OpenCV's log lines, per-stage timings, every tuning candidate (on stderr)");
    // Global options may follow the command too: `vkface align ... --verbose`.
    app.fallthrough();
    vkface::tools::addRegisteredCommands(app, global);
    if (argc == 1) {
        std::fputs(app.help().c_str(), stdout);
        return 0;
    }
    if (const char* command = unknownCommand(app, argc, argv)) {
        std::string names;
        for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
            names += (names.empty() ? "" : ", ") + sub->get_name();
        }
        fmt::print(stderr, "vkface: '{}' is not a command; the commands are: {} (vkface --help says more)\n", command,
                   names);
        return kUsageError;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : kUsageError;
    } catch (const std::bad_alloc&) {
        fmt::print(stderr, "vkface: error: out of memory (a size or count too large for this machine?)\n");
        return vkface::tools::kRunTimeError;
    } catch (const std::exception& e) {
        fmt::print(stderr, "vkface: internal error: {}\n", e.what());
        return kInternalError;
    }
    return vkface::tools::exitCode();
}
