#include "train/frame_inputs.hpp"

#include <fmt/format.h>

#include <cstring>

namespace vkface::train {

Result<FrameInputs> FrameInputs::create(DeviceContext& device, const synth::Dataset& dataset, synth::Camera camera,
                                        face::NetworkKind kind, const face::NetworkConfig& config, bool twoFrames,
                                        std::uint32_t batch) {
    VKFACE_CHECK(batch > 0);
    FrameInputs in;
    in.dataset_ = &dataset;
    in.camera_ = camera;
    in.batch_ = batch;
    in.frameOffset_ = config.frameOffset;
    in.twoFrames_ = twoFrames;
    const synth::StoredLayout stored = dataset.layout(camera);
    const std::uint32_t channels = synth::storedChannels(camera);
    if (channels != face::inputChannels(kind)) {
        return makeError(fmt::format("the {} network reads {}-channel frames, but the dataset's {} camera stores {}",
                                     face::kindName(kind), face::inputChannels(kind), synth::cameraName(camera),
                                     channels));
    }
    const ops::PixelFormat format = channels == 3 ? ops::PixelFormat::Rgb8 : ops::PixelFormat::Gray8;
    in.frame_ = {format, stored.width, stored.height, 0, 0};
    in.field_ = {stored.fieldX, stored.fieldY, stored.fieldWidth, stored.fieldHeight};
    // As the face model sets them up (face_model.cpp): two passes with their taps unrolled for the known crop.
    // Each op's row buffer serves one item at a time, so Preprocess::record puts each item in a round of its own
    // (two barriers each); the one-pass filter would need as many, as its dispatches bind that buffer too.
    ops::PreprocessConfig large{format, config.largeWidth, config.largeHeight, channels, true};
    ops::PreprocessConfig small{format, config.smallWidth, config.smallHeight, channels, true};
    for (ops::PreprocessConfig* c : {&large, &small}) {
        c->maxCropRows = in.field_.height;
        c->rowTaps = ops::rowTapsFor(in.field_.width, c->outWidth);
        c->columnTaps = ops::rowTapsFor(in.field_.height, c->outHeight);
    }
    VKFACE_ASSIGN(in.large_, ops::Preprocess::create(device, large, "eval preprocess large"));
    VKFACE_ASSIGN(in.small_, ops::Preprocess::create(device, small, "eval preprocess small"));
    const std::uint32_t perItem = in.twoFrames_ ? 2 : 1;
    const VkDeviceSize bytes = in.frame_.bytes() * batch * perItem;
    VKFACE_ASSIGN(in.staging_, Buffer::create(device, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload,
                                              "eval frames upload"));
    VKFACE_ASSIGN(in.frames_, Buffer::create(device, bytes, kStorageUsage, MemoryUse::Device, "eval frames"));
    VKFACE_TRY(in.large_.check(in.frame_, in.field_, in.frames_.allocatedSize()));
    VKFACE_TRY(in.small_.check(in.frame_, in.field_, in.frames_.allocatedSize()));
    std::memset(in.staging_.mapped(), 0, bytes);
    for (bool previous : in.twoFrames_ ? std::vector<bool>{false, true} : std::vector<bool>{false}) {
        for (bool isLarge : {true, false}) {
            in.names_.push_back(face::frameInput(previous, isLarge));
        }
    }
    return in;
}

Result<void> FrameInputs::load(std::span<const std::uint64_t> indices) {
    VKFACE_CHECK(indices.size() <= batch_);
    auto* staging = static_cast<std::uint8_t*>(staging_.mapped());
    const std::uint64_t frameBytes = frame_.bytes();
    for (std::size_t item = 0; item < indices.size(); ++item) {
        for (std::uint32_t which = 0; which < (twoFrames_ ? 2u : 1u); ++which) {
            const std::uint64_t index =
                which == 0 ? indices[item] : dataset_->previous(camera_, indices[item], frameOffset_);
            VKFACE_ASSIGN(const renderer::Image image, dataset_->image(camera_, index));
            VKFACE_CHECK(image.pixels.size() == frameBytes);
            std::memcpy(staging + (which * batch_ + item) * frameBytes, image.pixels.data(), frameBytes);
        }
    }
    return {};
}

void FrameInputs::record(Recorder& recorder, const std::map<std::string, TensorView>& inputs) const {
    VkBufferCopy region{0, 0, staging_.size()};
    vkCmdCopyBuffer(recorder.commandBuffer(), staging_.handle(), frames_.handle(), 1, &region);
    recorder.barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_SHADER_READ_BIT);
    std::vector<ops::Preprocess::Job> jobs;
    // Item by item, so that each round of Preprocess::record holds both scales.
    for (std::uint32_t item = 0; item < batch_; ++item) {
        for (const std::string& name : names_) {
            const bool previous = name.starts_with("frame_tk");
            const bool isLarge = name.ends_with("large");
            const auto it = inputs.find(name);
            VKFACE_CHECK(it != inputs.end() && it->second.shape.n == batch_);
            ops::FrameLayout frame = frame_;
            frame.byteOffset = static_cast<std::uint32_t>(((previous ? batch_ : 0) + item) * frame_.bytes());
            jobs.push_back({isLarge ? &large_ : &small_, frames_.handle(), frame, field_, ops::Normalization{},
                            it->second.items(item, 1), frames_.allocatedSize()});
        }
    }
    ops::Preprocess::record(recorder, jobs);
    recorder.computeBarrier();
}

} // namespace vkface::train
