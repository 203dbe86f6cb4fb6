#include "engine/ops/fully_connected.hpp"

#include "kernels/config.h"

#include <cmath>
#include <cstring>
#include <fmt/format.h>

namespace vkface::ops {

namespace {

std::uint32_t ceilDiv(std::uint64_t a, std::uint64_t b) {
    return static_cast<std::uint32_t>((a + b - 1) / b);
}

std::uint32_t outputsPer(const FullyConnectedConfig& c, const FullyConnectedTiling& t) {
    return t.words * 4 * precisionInfo(c.precision).weightsPerWord;
}

// Bytes of the weights of one invocation's outputs, over all input features.
std::uint64_t groupBytes(const FullyConnectedConfig& c, const FullyConnectedTiling& t) {
    return std::uint64_t(c.inFeatures) * t.words * 16;
}

std::vector<std::uint32_t> constants(const FullyConnectedConfig& c, const FullyConnectedTiling& t,
                                     std::uint32_t outputs, std::uint32_t phase) {
    return {c.inFeatures,     outputs,  c.outFeatures,
            c.relu ? 1u : 0u, t.kSplit, t.words,
            t.batchTile,      phase,    precisionInfo(c.precision).format,
            t.unroll};
}

} // namespace

FullyConnectedTiling fullyConnectedTiling(const FullyConnectedConfig& c, const DeviceContext&) {
    FullyConnectedTiling t;
    t.batchTile = c.maxBatch >= 4 ? 4 : c.maxBatch;
    // Enough workgroups for every core or compute unit: split the input features when the outputs alone
    // give too few, keeping at least 64 features per slice.
    const std::uint32_t groupsX = ceilDiv(ceilDiv(c.outFeatures, outputsPer(c, t)), VKFACE_WG_FC);
    const std::uint32_t wanted = ceilDiv(64, groupsX);
    t.kSplit = std::max<std::uint32_t>(1, std::min(wanted, c.inFeatures / 64));
    return t;
}

std::uint32_t FullyConnected::outputsPerInvocation() const {
    return outputsPer(config_, tiling_);
}

Result<FullyConnected> FullyConnected::create(DeviceContext& device, const FullyConnectedConfig& config,
                                              std::string_view name) {
    return create(device, config, fullyConnectedTiling(config, device), name);
}

Result<FullyConnected> FullyConnected::create(DeviceContext& device, const FullyConnectedConfig& config,
                                              const FullyConnectedTiling& tiling, std::string_view name) {
    if (config.inFeatures == 0 || config.outFeatures == 0 || config.maxBatch == 0) {
        return makeError(fmt::format("'{}': a fully connected layer needs positive input and output features and "
                                     "batch",
                                     name));
    }
    VKFACE_CHECK(tiling.kSplit > 0 && tiling.words > 0 && tiling.batchTile > 0 && tiling.unroll > 0);
    FullyConnected op;
    op.device_ = &device;
    op.config_ = config;
    op.tiling_ = tiling;
    op.name_ = name;

    const std::uint64_t limit = config.maxChunkBytes ? config.maxChunkBytes : device.limits().maxStorageBufferRange;
    const std::uint32_t groupsPerChunk = static_cast<std::uint32_t>(limit / groupBytes(config, tiling));
    if (groupsPerChunk == 0) {
        return makeError(fmt::format("'{}': one output feature's {} input weights exceed the device's largest "
                                     "storage-buffer binding ({} bytes)",
                                     name, config.inFeatures, limit),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    const std::uint32_t featuresPerChunk = groupsPerChunk * outputsPer(config, tiling);
    for (std::uint32_t begin = 0; begin < config.outFeatures; begin += featuresPerChunk) {
        Chunk chunk;
        chunk.featureBegin = begin;
        chunk.features = std::min(featuresPerChunk, config.outFeatures - begin);
        const std::string label = op.chunks_.empty() ? fmt::format("{} (fully_connected)", name)
                                                     : fmt::format("{} (from feature {})", name, begin);
        VKFACE_ASSIGN(chunk.pipeline,
                      ComputePipeline::create(device, {"fully_connected", constants(config, tiling, chunk.features, 0),
                                                       6, sizeof(kernels::FullyConnectedParams), label}));
        op.chunks_.push_back(std::move(chunk));
    }
    if (tiling.kSplit > 1) {
        VKFACE_ASSIGN(op.reduce_,
                      ComputePipeline::create(
                          device, {"fully_connected", constants(config, tiling, config.outFeatures, 1), 6,
                                   sizeof(kernels::FullyConnectedParams), fmt::format("{} (split-K sum)", name)}));
        VKFACE_ASSIGN(op.scratch_,
                      Buffer::create(device, std::uint64_t(tiling.kSplit) * config.maxBatch * config.outFeatures * 4,
                                     kStorageUsage, MemoryUse::Device, fmt::format("{} partial sums", name)));
    }
    return op;
}

Result<void> FullyConnected::upload(std::span<const float> weights, std::span<const float> bias) {
    const FullyConnectedConfig& c = config_;
    const std::uint32_t K = c.inFeatures;
    if (weights.size() != std::size_t(c.outFeatures) * K) {
        return makeError(fmt::format("'{}': {} weights given, {} expected ({}x{})", name_, weights.size(),
                                     std::size_t(c.outFeatures) * K, c.outFeatures, K));
    }
    if (!bias.empty() && bias.size() != c.outFeatures) {
        return makeError(fmt::format("'{}': {} bias values given, {} expected", name_, bias.size(), c.outFeatures));
    }
    // Int8: one symmetric scale per output feature, its largest weight mapped to 127.
    std::vector<float> scales(c.outFeatures, 1.0f);
    if (c.precision == Precision::Int8) {
        for (std::uint32_t o = 0; o < c.outFeatures; ++o) {
            float largest = 0;
            for (std::uint32_t k = 0; k < K; ++k) {
                largest = std::max(largest, std::abs(weights[std::size_t(o) * K + k]));
            }
            scales[o] = largest > 0 ? largest / 127.0f : 1.0f;
        }
    }
    const std::uint32_t perWord = precisionInfo(c.precision).weightsPerWord;
    const std::uint32_t width = outputsPerInvocation();

    // Each chunk is [K][its features padded to whole invocations], in the storage type, so that for every
    // k an invocation's weights are consecutive.
    std::vector<std::uint64_t> chunkBytes;
    std::uint64_t total = 0;
    for (const Chunk& chunk : chunks_) {
        chunkBytes.push_back(std::uint64_t(ceilDiv(chunk.features, width)) * width / perWord * 4 * K);
        total += chunkBytes.back();
    }
    const std::uint64_t fullChunk = chunkBytes.front();
    VKFACE_ASSIGN(weights_, SplitBuffer::create(*device_, total, fullChunk, kStorageUsage, MemoryUse::Device,
                                                fmt::format("{} weights", name_), fullChunk));
    VKFACE_CHECK(weights_.chunkCount() == chunks_.size());

    std::vector<std::uint32_t> words;
    for (std::size_t i = 0; i < chunks_.size(); ++i) {
        const Chunk& chunk = chunks_[i];
        const std::uint32_t padded = static_cast<std::uint32_t>(chunkBytes[i] / 4 / K) * perWord;
        words.assign(chunkBytes[i] / 4, 0u);
        for (std::uint32_t k = 0; k < K; ++k) {
            for (std::uint32_t o = 0; o < chunk.features; ++o) {
                const std::uint32_t feature = chunk.featureBegin + o;
                const float w = weights[std::size_t(feature) * K + k];
                const std::size_t index = std::size_t(k) * padded + o; // weight index within the chunk
                std::uint32_t& word = words[index / perWord];
                const std::uint32_t slot = static_cast<std::uint32_t>(index % perWord);
                switch (c.precision) {
                case Precision::Fp32:
                    std::memcpy(&word, &w, 4);
                    break;
                case Precision::Fp16:
                    word |= std::uint32_t(toHalf(w)) << (16 * slot);
                    break;
                case Precision::Int8: {
                    const long q = std::lround(std::clamp(w / scales[feature], -127.0f, 127.0f));
                    word |= (static_cast<std::uint32_t>(q) & 0xffu) << (8 * slot);
                    break;
                }
                }
            }
        }
        VKFACE_TRY(uploadBytes(*device_, weights_.chunk(i), 0, std::as_bytes(std::span(words))));
    }

    std::vector<float> b(c.outFeatures, 0.0f);
    std::copy(bias.begin(), bias.end(), b.begin());
    VKFACE_ASSIGN(
        bias_, Buffer::create(*device_, b.size() * 4, kStorageUsage, MemoryUse::Device, fmt::format("{} bias", name_)));
    VKFACE_TRY(uploadBytes(*device_, bias_, 0, std::as_bytes(std::span(b))));
    VKFACE_ASSIGN(scales_, Buffer::create(*device_, scales.size() * 4, kStorageUsage, MemoryUse::Device,
                                          fmt::format("{} scales", name_)));
    return uploadBytes(*device_, scales_, 0, std::as_bytes(std::span(scales)));
}

std::uint64_t FullyConnected::flops(std::uint32_t batch) const {
    return 2ull * batch * config_.inFeatures * config_.outFeatures;
}

std::uint64_t FullyConnected::weightBytes() const {
    return weights_.size() + bias_.size() + scales_.size();
}

void FullyConnected::record(Recorder& recorder, const TensorView& input, const TensorView& output) const {
    VKFACE_CHECK_MSG(bias_, "FullyConnected::record before upload");
    const std::uint32_t batch = input.shape.n;
    VKFACE_CHECK(batch <= config_.maxBatch && output.shape.n == batch);
    VKFACE_CHECK(input.shape.perItem() == config_.inFeatures && output.shape.perItem() == config_.outFeatures);
    const BoundView in = bindView(recorder.device(), input), out = bindView(recorder.device(), output);
    // Split-K needs somewhere to put partial sums; without it the output is bound there again, unused.
    const BufferBinding scratch = scratch_ ? bind(scratch_) : out.binding;
    const std::string shapes = toString(input.shape) + " -> " + toString(output.shape);
    const std::string kernel = fmt::format("fully_connected ({})", precisionInfo(config_.precision).name);
    for (std::size_t i = 0; i < chunks_.size(); ++i) {
        const Chunk& chunk = chunks_[i];
        const kernels::FullyConnectedParams params{batch,           in.view.offset,     input.batchStride,
                                                   out.view.offset, output.batchStride, chunk.featureBegin};
        const BufferBinding buffers[] = {in.binding,   bind(weights_.chunk(i)), bind(bias_), out.binding, scratch,
                                         bind(scales_)};
        const std::uint32_t groups = ceilDiv(chunk.features, outputsPerInvocation());
        const std::uint64_t bytes = weights_.chunk(i).size() + std::uint64_t(batch) * config_.inFeatures * 4 +
                                    std::uint64_t(batch) * chunk.features * 4;
        recorder.dispatch(chunk.pipeline, buffers, params,
                          Groups{ceilDiv(groups, VKFACE_WG_FC), tiling_.kSplit, ceilDiv(batch, tiling_.batchTile)},
                          {chunks_.size() == 1 ? name_ : fmt::format("{} [{}]", name_, i), kernel, shapes,
                           2ull * batch * config_.inFeatures * chunk.features, bytes});
    }
    if (tiling_.kSplit > 1) {
        recorder.computeBarrier();
        const kernels::FullyConnectedParams params{batch,           in.view.offset,     input.batchStride,
                                                   out.view.offset, output.batchStride, 0};
        const BufferBinding buffers[] = {in.binding,  bind(weights_.chunk(0)), bind(bias_),
                                         out.binding, bind(scratch_),          bind(scales_)};
        recorder.dispatch(reduce_, buffers, params, groupsFor(config_.outFeatures, VKFACE_WG_FC, batch),
                          {name_ + " (sum)", "fully_connected (split-K sum)", shapes,
                           std::uint64_t(batch) * config_.outFeatures * tiling_.kSplit,
                           std::uint64_t(batch) * config_.outFeatures * (tiling_.kSplit + 2) * 4});
    }
}

} // namespace vkface::ops
