// The synthetic user's source in a build without synth/ (a developer's VKFACE_SKIP_MODULES): a clear error.
#include "live/synthetic_source.hpp"

namespace vkface::live {

const std::vector<std::string>& builtInSentences() {
    static const std::vector<std::string> none;
    return none;
}

Result<LiveSources> openSyntheticSources(const SyntheticOptions&) {
    return makeError("this build has no synthetic user (the synth module is left out of it); give --replay "
                     "SESSION, --mouth-camera /dev/videoN or --scripted-cameras");
}

} // namespace vkface::live
