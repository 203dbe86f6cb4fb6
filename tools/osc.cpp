// vkface osc: lists the OSC addresses each rig shape is sent to (stream/osc_mapping.hpp), in the Babble form
// and as VRChat avatar parameters, with a mapping file's changes, and the shapes a scheme does not send.
#include "tools/commands.hpp"

#include "stream/osc_mapping.hpp"

#include <fmt/format.h>

namespace vkface::tools {

namespace {

struct OscOptions {
    std::string scheme = "all";
    std::string mapping;
    bool list = true; // the only thing this command does; --list is accepted for scripts that say so
};

Result<void> runOsc(const OscOptions& o) {
    std::vector<stream::OscScheme> schemes = {stream::OscScheme::Babble, stream::OscScheme::VrchatV2};
    if (o.scheme != "all") {
        VKFACE_ASSIGN(const stream::OscScheme one, stream::parseOscScheme(o.scheme));
        schemes = {one};
    } else if (!o.mapping.empty()) {
        return makeError("--mapping changes one scheme: give --scheme babble or --scheme vrchat");
    }
    for (stream::OscScheme scheme : schemes) {
        stream::OscMapping mapping = stream::defaultOscMapping(scheme);
        if (!o.mapping.empty()) {
            VKFACE_ASSIGN(mapping, stream::loadOscMapping(o.mapping, std::move(mapping)));
        }
        const std::string title =
            fmt::format("{} (UDP to 127.0.0.1:{} by default){}", stream::oscSchemeName(scheme),
                        stream::defaultOscPort(scheme), o.mapping.empty() ? "" : fmt::format(", with {}", o.mapping));
        fmt::print("{}\n", stream::describeOscMapping(mapping, title));
    }
    return {};
}

void setupOsc(CLI::App& cmd, GlobalOptions&) {
    static OscOptions o;
    cmd.description("List the OSC addresses each rig shape is sent to, and the shapes a scheme does not send");
    cmd.add_option("--scheme", o.scheme, "babble, vrchat or all")->capture_default_str();
    cmd.add_option("--mapping", o.mapping, "a JSON mapping file to apply (stream/osc_mapping.hpp has the format)");
    cmd.add_flag("--list", o.list, "list the addresses (the default)");
    cmd.callback([] {
        if (Result<void> r = runOsc(o); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(osc, setupOsc);

} // namespace vkface::tools
