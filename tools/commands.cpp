#include "tools/commands.hpp"

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace vkface::tools {

namespace {

struct Entry {
    std::string name;
    CommandSetup setup;
};

std::vector<Entry>& registry() {
    static std::vector<Entry> entries;
    return entries;
}

int gExitCode = 0;

} // namespace

CommandRegistration::CommandRegistration(const char* identifier, CommandSetup setup) {
    std::string name = identifier;
    std::replace(name.begin(), name.end(), '_', '-');
    registry().push_back({std::move(name), setup});
}

void addRegisteredCommands(CLI::App& app, GlobalOptions& global) {
    std::vector<Entry> entries = registry();
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.name < b.name; });
    for (const Entry& e : entries) {
        CLI::App* command = app.add_subcommand(e.name);
        e.setup(*command, global);
    }
}

int exitCode() {
    return gExitCode;
}
void setExitCode(int code) {
    gExitCode = code;
}

void fail(const std::string& message) {
    std::fprintf(stderr, "vkface: error: %s\n", message.c_str());
    gExitCode = 1;
}

std::unique_ptr<DeviceContext> openDevice(const GlobalOptions& global, DeviceOptions options) {
    if (!global.device.empty()) {
        options.deviceSelector = global.device;
    }
    if (global.validation) {
        options.validation = Validation::Synchronization;
    }
    Result<std::unique_ptr<DeviceContext>> device = DeviceContext::create(options);
    if (!device) {
        fail(device.error().message);
        return nullptr;
    }
    return std::move(device).value();
}

} // namespace vkface::tools
