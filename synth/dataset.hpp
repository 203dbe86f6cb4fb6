// Training datasets: a folder of frames per camera, their labels and a description of how it was made.
//
//   dataset.json        how it was made (generator, seeds, identities and their split, sequences with their
//                       conditions and scripts, frame counts, image sizes) and "complete": written first with
//                       false, rewritten last with true once every file is on the disk
//   mouth/labels.csv    the label format (rig/labels.hpp): frame,time,<the rig's 57 shapes>,neutral
//   mouth/index.csv     frame,bytes: each image file's size, so a truncated or missing file is found at open
//   mouth/000000.png …  one lossless PNG per frame, numbered from 0 across the whole dataset
//   eye/…               the same for the eye camera (gray PNGs), and where the frames' gaze is known
//   eye/gaze.csv        frame,time,yaw,pitch: where the eyes look in each eye frame, degrees (renderer::Gaze:
//                       yaw towards the subject's left, pitch up). Not a label of the rig, so not in labels.csv
//                       (whose columns are the rig's shapes); the eye camera's entry in dataset.json names it
//
// Frames come in sequences (one subject's session, in time order), laid end to end on one clock, so the
// labels' frames and times increase through the whole file. The frame k earlier (the networks' I^(t-k)) is
// index - k within the same sequence (previous()); it is never stored twice.
//
// What is stored: each camera's whole field of view, widened by a margin for augmentation (translation,
// rotation, scaling), at a small size: the field covers `field` (80x60, a little more than the networks'
// 65x58 input, so taking the crop and resizing it is always a downscale), and the stored image is 96x72, 10%
// more on each side. Synthetic frames are rendered so (headset.hpp, fieldScale 1.2); frames of real
// recordings are shrunk to the field and the margin repeats their edge (the camera saw no further); the
// description says which ("margin"). 96x72 RGB PNGs of the mouth are about 10 KB, so 100,000 frames take
// about 1 GB.
#pragma once

#include "renderer/image_io.hpp"
#include "rig/labels.hpp"
#include "synth/headset.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vkface::synth {

constexpr const char* kDatasetGenerator = "vkface synth 1";
constexpr const char* kGazeHeader = "frame,time,yaw,pitch";

struct StoredLayout {
    std::uint32_t width = 96, height = 72;
    // The camera's own field of view within the stored image.
    std::uint32_t fieldX = 8, fieldY = 6, fieldWidth = 80, fieldHeight = 60;
    float fieldScale() const { return static_cast<float>(width) / static_cast<float>(fieldWidth); }
};
StoredLayout storedLayout(Camera camera);
std::uint32_t storedChannels(Camera camera); // 3 mouth (RGB), 1 eye (gray)
double cameraFps(Camera camera);             // 30 mouth, 60 eye

// One subject's session in a dataset.
struct Sequence {
    std::uint32_t identity = 0; // the identity's seed (synthetic), or 0 for a recording
    Split split = Split::Training;
    std::uint32_t session = 0;
    double start = 0;                      // on the dataset's clock, seconds
    double duration = 0;                   // seconds
    std::array<std::uint64_t, 2> first{};  // per Camera: the sequence's first frame
    std::array<std::uint64_t, 2> frames{}; // per Camera: how many
    nlohmann::json about;                  // conditions, script, source: how the sequence was made
};

// A performance as the dataset writer samples it: what the cameras see at any time in [0, duration].
struct Take {
    std::uint32_t identitySeed = 0;
    Split split = Split::Training;
    std::uint32_t session = 0;
    double duration = 0;
    std::function<Moment(double t)> at;
    nlohmann::json about;
};

struct DatasetOptions {
    bool mouth = true;
    bool eye = true;
    bool force = false;           // replace an existing folder
    std::size_t queueFrames = 64; // frames rendered ahead of the encoder thread
    nlohmann::json description;   // what made the dataset (seeds, identities, command): kept in dataset.json
};

// Writes a dataset. Frames are encoded and written on a thread of the writer's own while the caller
// renders the next ones.
class DatasetWriter {
public:
    // Creates `folder`: an existing one is refused unless options.force (then it is removed first).
    static Result<std::unique_ptr<DatasetWriter>> create(const std::filesystem::path& folder,
                                                         const DatasetOptions& options);
    ~DatasetWriter();

    bool has(Camera camera) const { return camera == Camera::Mouth ? options_.mouth : options_.eye; }
    // Sequences are written one at a time, frames of each camera in time order. `time` is the frame's time
    // within the sequence; `image` is at the stored size. `gaze` where it is known (synthetic frames): the
    // eye camera's gaze.csv is written when every eye frame has one.
    Result<void> beginSequence(Sequence sequence);
    Result<void> addFrame(Camera camera, double time, renderer::Image image, const Weights& weights, float neutral,
                          std::optional<renderer::Gaze> gaze = std::nullopt);
    Result<void> endSequence();
    // Writes the labels, the indexes and the description with "complete": true. After a failure (a full
    // disk) the description stays "complete": false with the reason, and the error is returned.
    Result<void> finish();

    std::uint64_t frames(Camera camera) const;
    const std::filesystem::path& folder() const { return folder_; }

private:
    struct Encoder;
    DatasetWriter() = default;
    Result<void> writeDescription(bool complete, const std::string& reason);
    Result<void> fail(Error error);

    std::filesystem::path folder_;
    DatasetOptions options_;
    std::vector<Sequence> sequences_;
    std::optional<Sequence> open_;
    std::array<rig::LabelTable, 2> labels_;
    std::unique_ptr<Encoder> encoder_;
    std::optional<std::string> failure_;
    std::string gazeRows_; // gaze.csv's rows so far
    bool gazeKnown_ = true, gazeWritten_ = false;
    bool finished_ = false;
};

struct RenderProgress {
    std::uint64_t frames = 0; // written so far, both cameras
    std::uint64_t total = 0;
};

// Renders `take` through `headset` (at the stored sizes) into `writer` as one sequence: mouth frames at
// 30 fps and eye frames at 60 fps over its duration. `progress` is called after each frame.
Result<void> writeTake(DatasetWriter& writer, SyntheticHeadset& headset, const Take& take,
                       const std::function<void(std::uint64_t framesDone)>& progress = {});
// The headset options that render a camera at its stored size and field (storedLayout).
HeadsetOptions storedHeadsetOptions(std::uint32_t session);
// Frames a take of `duration` seconds gives a camera.
std::uint64_t framesOver(Camera camera, double duration);

// Reads a dataset for training and checking. Opening checks the description is complete, the labels and
// indexes agree with it and every frame file is there at its recorded size; errors name the file.
class Dataset {
public:
    static Result<Dataset> open(const std::filesystem::path& folder);

    const nlohmann::json& description() const { return description_; }
    bool has(Camera camera) const;
    std::uint64_t frames(Camera camera) const;
    StoredLayout layout(Camera camera) const { return storedLayout(camera); }
    const std::vector<Sequence>& sequences() const { return sequences_; }
    const rig::LabelTable& labels(Camera camera) const { return labels_[static_cast<int>(camera)]; }
    // Where the eyes look in an eye frame; nullopt where the dataset does not say (no eye/gaze.csv).
    std::optional<renderer::Gaze> gaze(std::uint64_t eyeFrame) const;

    // The frame's image (decoded, checked against the stored size); an error names a damaged file.
    Result<renderer::Image> image(Camera camera, std::uint64_t index) const;
    std::filesystem::path imagePath(Camera camera, std::uint64_t index) const;
    // The index of the frame `k` earlier in the same sequence; a sequence's first frames give its first.
    std::uint64_t previous(Camera camera, std::uint64_t index, std::uint64_t k) const;
    const Sequence& sequenceOf(Camera camera, std::uint64_t index) const;
    std::uint32_t identityOf(Camera camera, std::uint64_t index) const { return sequenceOf(camera, index).identity; }
    Split splitOf(Camera camera, std::uint64_t index) const { return sequenceOf(camera, index).split; }
    // What the subject was doing at the frame, from its sequence's script segments (segmentKindName's names:
    // "neutral", "sentence", "expression", "eye-expression"); empty where the description does not say (a
    // recording, a dataset written before segments were kept).
    std::string segmentOf(Camera camera, std::uint64_t index) const;
    // Decodes every frame: finds damage inside files (a PNG's checksums) that open() does not read.
    Result<void> verify() const;

private:
    std::filesystem::path folder_;
    nlohmann::json description_;
    std::vector<Sequence> sequences_;
    std::array<rig::LabelTable, 2> labels_;
    std::array<bool, 2> has_{};
    std::vector<renderer::Gaze> gaze_; // per eye frame, or empty
};

std::string frameFileName(std::uint64_t index); // "000042.png"

} // namespace vkface::synth
