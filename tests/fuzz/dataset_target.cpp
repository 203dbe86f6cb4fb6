// A training dataset as the trainer reads it (synth/dataset.hpp): opened, then every frame's image and its
// earlier frames (the networks' I^(t-k)) looked up, as a training batch does.
#include "synth/dataset.hpp"
#include "tests/fuzz/split.hpp"

#include <array>
#include <cmath>
#include <string>

namespace vkface::fuzz {

namespace {

// The files the parts go to, in order (targets.hpp); a file with no part is absent.
constexpr std::array<const char*, 9> kFiles = {
    "dataset.json",   "mouth/labels.csv", "mouth/index.csv", "mouth/000000.png", "mouth/000001.png",
    "eye/labels.csv", "eye/index.csv",    "eye/000000.png",  "eye/gaze.csv",
};

// A fuzz input is small: more frames than this are only more of the same checks.
constexpr std::uint64_t kFramesRead = 8;

bool readFrames(const synth::Dataset& dataset) {
    bool allRead = true;
    for (synth::Camera camera : {synth::Camera::Mouth, synth::Camera::Eye}) {
        if (!dataset.has(camera)) {
            continue;
        }
        const std::uint64_t frames = dataset.frames(camera);
        VKFACE_CHECK(frames > 0);
        for (std::uint64_t i = 0; i < std::min(frames, kFramesRead); ++i) {
            const synth::Sequence& sequence = dataset.sequenceOf(camera, i);
            const std::uint64_t earlier = dataset.previous(camera, i, 2);
            VKFACE_CHECK(earlier <= i && earlier >= sequence.first[static_cast<int>(camera)]);
            (void)dataset.identityOf(camera, i);
            if (camera == synth::Camera::Eye && dataset.gaze(i)) {
                VKFACE_CHECK(std::abs(dataset.gaze(i)->yaw) <= 1.6f && std::abs(dataset.gaze(i)->pitch) <= 1.6f);
            }
            Result<renderer::Image> image = dataset.image(camera, i);
            if (!image) {
                VKFACE_CHECK(!image.error().message.empty());
                allRead = false;
                continue;
            }
            const synth::StoredLayout layout = dataset.layout(camera);
            VKFACE_CHECK(image->width == layout.width && image->height == layout.height &&
                         image->pixels.size() == std::size_t{layout.width} * layout.height * image->channels);
        }
    }
    return allRead;
}

} // namespace

bool loadDataset(Bytes data) {
    const std::vector<Bytes> parts = splitParts(data, kFiles.size());
    const std::filesystem::path folder = scratchFolder() / "dataset";
    std::filesystem::create_directories(folder / "mouth");
    std::filesystem::create_directories(folder / "eye");
    for (std::size_t i = 0; i < kFiles.size(); ++i) {
        const std::filesystem::path file = folder / kFiles[i];
        if (i < parts.size()) {
            writeFile(file, parts[i]);
        } else {
            std::filesystem::remove(file);
        }
    }
    Result<synth::Dataset> dataset = synth::Dataset::open(folder);
    if (!dataset) {
        VKFACE_CHECK(!dataset.error().message.empty());
        return false;
    }
    return readFrames(*dataset);
}

} // namespace vkface::fuzz
