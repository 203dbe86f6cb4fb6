// The network outputs in a build without stream/ (a developer's VKFACE_SKIP_MODULES): a clear error when
// one is asked for.
#include "live/stream_sinks.hpp"

namespace vkface::live {

Result<void> addStreamSinks(const StreamOutputs& o, std::vector<std::unique_ptr<WeightSink>>&) {
    if (o.babble || o.vrchat || o.udp) {
        return makeError("this build has no stream module (it is left out of it): OSC and raw UDP cannot be sent");
    }
    return {};
}

Result<OutputFilter> outputFilter(const ShapingSpec& spec) {
    if (!spec.remapFile.empty()) {
        return makeError("this build has no stream module (it is left out of it): no range remap");
    }
    return OutputFilter();
}

} // namespace vkface::live
