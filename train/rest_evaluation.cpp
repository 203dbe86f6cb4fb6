#include "train/rest_evaluation.hpp"

#include "engine/network.hpp"
#include "engine/recorded_commands.hpp"
#include "train/frame_inputs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <set>

namespace vkface::train {

namespace {

constexpr VkPipelineStageFlags kAllWork = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;

struct Range {
    std::uint64_t first = 0, count = 0;
};

// The mouth sequences that hold `frames`, in dataset order.
std::vector<Range> sequencesOf(const synth::Dataset& d, const std::vector<std::uint64_t>& frames) {
    const int c = static_cast<int>(synth::Camera::Mouth);
    const std::set<std::uint64_t> wanted(frames.begin(), frames.end());
    std::vector<Range> out;
    for (const synth::Sequence& s : d.sequences()) {
        const auto it = wanted.lower_bound(s.first[c]);
        if (s.frames[c] > 0 && it != wanted.end() && *it < s.first[c] + s.frames[c]) {
            out.push_back({s.first[c], s.frames[c]});
        }
    }
    return out;
}

} // namespace

std::uint64_t restFrames(const synth::Dataset& dataset, const std::vector<std::uint64_t>& frames) {
    std::uint64_t total = 0;
    for (const Range& r : sequencesOf(dataset, frames)) {
        total += r.count;
    }
    return total;
}

Result<std::map<std::uint64_t, float>> restLogits(DeviceContext& device, const synth::Dataset& dataset,
                                                  const LoadedNetwork& model, const std::vector<std::uint64_t>& frames,
                                                  std::uint32_t batch, const face::RestReferenceOptions& rest,
                                                  const std::function<void(std::uint64_t)>& progress) {
    VKFACE_CHECK(face::usesRest(model.kind, model.config) && batch > 0);
    const std::vector<Range> sequences = sequencesOf(dataset, frames);
    const std::set<std::uint64_t> wanted(frames.begin(), frames.end());
    const std::uint32_t n = static_cast<std::uint32_t>(std::min<std::size_t>(batch, sequences.size()));
    std::map<std::uint64_t, float> logits;
    if (n == 0) {
        return logits;
    }
    VKFACE_ASSIGN(FrameInputs inputs,
                  FrameInputs::create(device, dataset, synth::Camera::Mouth, model.kind, model.config, false, n));
    NetworkOptions options;
    options.batch = n;
    options.name = "eval neutral (rest)";
    options.kernelPrefix = "neutral: ";
    Result<std::unique_ptr<Network>> created = Network::create(device, model.graph, options);
    if (!created) {
        return makeError(fmt::format("{}: {}", model.file, created.error().message));
    }
    std::unique_ptr<Network> network = std::move(*created);
    // The network's inputs in tensors of this pass, so that the host can read frame t and write the references.
    const face::NetworkConfig& c = model.config;
    std::map<std::string, Tensor> tensors;
    const std::uint32_t channels = face::inputChannels(model.kind);
    for (bool large : {true, false}) {
        const Shape shape{n, channels, large ? c.largeHeight : c.smallHeight, large ? c.largeWidth : c.smallWidth};
        for (const std::string& name : {face::frameInput(false, large), face::restInput(large)}) {
            VKFACE_ASSIGN(tensors[name], Tensor::create(device, {shape}, "eval " + name));
        }
    }
    std::vector<NetworkBinding> bindings;
    std::map<std::string, TensorView> frameViews;
    for (const auto& [name, t] : tensors) {
        bindings.push_back({name, t.view()});
        if (name.starts_with("frame_t.")) {
            frameViews[name] = t.view();
        }
    }
    const std::size_t large = tensors.at(face::frameInput(false, true)).shape().perItem();
    const std::size_t small = tensors.at(face::frameInput(false, false)).shape().perItem();
    // One submission a frame: the references in through a host-written buffer, frame t's inputs and the logits
    // out through a host-read one (each in the layout of the tensors: large for the batch, then small).
    const VkDeviceSize refBytes = n * (large + small) * sizeof(float);
    VKFACE_ASSIGN(Buffer upload, Buffer::create(device, refBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload,
                                                "eval rest references upload"));
    VKFACE_ASSIGN(Buffer readback,
                  Buffer::create(device, refBytes + n * sizeof(float), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                 MemoryUse::Readback, "eval rest frames and logits"));
    auto copy = [](Recorder& r, VkBuffer from, VkDeviceSize fromOffset, VkBuffer to, VkDeviceSize toOffset,
                   VkDeviceSize bytes) {
        const VkBufferCopy region{fromOffset, toOffset, bytes};
        vkCmdCopyBuffer(r.commandBuffer(), from, to, 1, &region);
    };
    const TensorView xl = tensors.at(face::frameInput(false, true)).view();
    const TensorView xs = tensors.at(face::frameInput(false, false)).view();
    const TensorView rl = tensors.at(face::restInput(true)).view();
    const TensorView rs = tensors.at(face::restInput(false)).view();
    const TensorView z = network->output(0).view();
    VKFACE_ASSIGN(RecordedCommands commands, RecordedCommands::create(device, "eval neutral rest reference"));
    const Result<void> recorded = commands.record(0, [&](Recorder& r) -> Result<void> {
        r.barrier(kAllWork, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT,
                  kAllWork, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
        copy(r, upload.handle(), 0, rl.buffer, VkDeviceSize(rl.offset) * 4, n * large * 4);
        copy(r, upload.handle(), n * large * 4, rs.buffer, VkDeviceSize(rs.offset) * 4, n * small * 4);
        inputs.record(r, frameViews); // its barrier makes the copies visible too
        VKFACE_TRY(network->record(r, bindings));
        r.barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_ACCESS_TRANSFER_READ_BIT);
        copy(r, xl.buffer, VkDeviceSize(xl.offset) * 4, readback.handle(), 0, n * large * 4);
        copy(r, xs.buffer, VkDeviceSize(xs.offset) * 4, readback.handle(), n * large * 4, n * small * 4);
        copy(r, z.buffer, VkDeviceSize(z.offset) * 4, readback.handle(), refBytes, n * 4);
        r.barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                  VK_ACCESS_HOST_READ_BIT);
        return {};
    });
    if (!recorded) {
        return recorded.error();
    }
    float* refs = static_cast<float*>(upload.mapped());
    const float* back = static_cast<const float*>(readback.mapped());
    const std::span<float> refLarge(refs, n * large), refSmall(refs + n * large, n * small);
    const std::span<const float> frameLarge(back, n * large), frameSmall(back + n * large, n * small);
    const std::span<const float> logit(back + n * (large + small), n);
    for (std::size_t begin = 0; begin < sequences.size(); begin += n) {
        const std::size_t count = std::min<std::size_t>(n, sequences.size() - begin);
        std::uint64_t longest = 0;
        for (std::size_t s = begin; s < begin + count; ++s) {
            longest = std::max(longest, sequences[s].count);
        }
        // Each item's state; items past `count` repeat the last sequence and are not counted.
        std::vector<face::RestReferenceState> states(n);
        std::vector<std::uint64_t> indices(n);
        for (std::uint64_t f = 0; f < longest; ++f) {
            for (std::uint32_t i = 0; i < n; ++i) {
                const Range& seq = sequences[begin + std::min<std::size_t>(i, count - 1)];
                indices[i] = seq.first + std::min(f, seq.count - 1);
            }
            VKFACE_TRY(inputs.load(indices));
            if (std::any_of(states.begin(), states.end(), [](const auto& s) { return s.restart; })) {
                // A reference starts on the frame itself, preprocessed as the network reads it: one run to get it.
                VKFACE_TRY(commands.submitAndWait(0));
                for (std::uint32_t i = 0; i < n; ++i) {
                    if (states[i].restart) {
                        face::startRestReference(refLarge.subspan(i * large, large),
                                                 frameLarge.subspan(i * large, large));
                        face::startRestReference(refSmall.subspan(i * small, small),
                                                 frameSmall.subspan(i * small, small));
                    }
                }
            }
            VKFACE_TRY(commands.submitAndWait(0));
            std::uint64_t ran = 0;
            for (std::uint32_t i = 0; i < n; ++i) {
                if (i >= count || f >= sequences[begin + i].count) {
                    states[i].restart = false; // a padding item, or a sequence already ended
                    continue;
                }
                ++ran;
                if (wanted.count(indices[i])) {
                    logits[indices[i]] = logit[i];
                }
                if (face::calledNeutral(logit[i], rest)) {
                    face::moveRestReference(refLarge.subspan(i * large, large), frameLarge.subspan(i * large, large),
                                            rest);
                    face::moveRestReference(refSmall.subspan(i * small, small), frameSmall.subspan(i * small, small),
                                            rest);
                }
                face::advanceRestState(logit[i], rest, states[i]);
            }
            if (progress) {
                progress(ran);
            }
        }
    }
    return logits;
}

} // namespace vkface::train
