#include "align/audio.hpp"
#include "tests/fuzz/targets.hpp"

#include <cmath>

namespace vkface::fuzz {

bool loadAudio(Bytes data) {
    const std::filesystem::path file = scratchFolder() / "a.wav";
    writeFile(file, data);
    Result<align::Audio> audio = align::readAudio(file);
    if (!audio) {
        VKFACE_CHECK(!audio.error().message.empty());
        return false;
    }
    VKFACE_CHECK(audio->sampleRate > 0);
    return true;
}

} // namespace vkface::fuzz
