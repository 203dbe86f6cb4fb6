#include "tools/commands.hpp"

#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
    CLI::App app{"vkface: real-time facial animation for VR headsets, on a Vulkan compute engine"};
    app.require_subcommand(1);
    vkface::tools::GlobalOptions global;
    app.add_option("--device", global.device, "Vulkan device: an index or part of its name (or VKFACE_DEVICE)");
    app.add_flag("--validation", global.validation, "Enable the Khronos validation layer (or VKFACE_VALIDATION=1)");
    vkface::tools::addRegisteredCommands(app, global);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    return vkface::tools::exitCode();
}
