#include "engine/ops/fully_connected.hpp"

#include "kernels/config.h"

#include <algorithm>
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

std::uint32_t slicesOf(const FullyConnectedConfig& c, const FullyConnectedTiling& t) {
    return ceilDiv(c.inFeatures, t.kSteps);
}

// Slices per block of the weight layout (fully_connected.comp LANE_BLOCK): a subgroup's, so that each subgroup
// reads one contiguous stream of weights, but at most 8 and never past the workgroup: a block's lanes then read
// 8 x words x 16 >= 128 contiguous bytes at each step (a GPU's whole cache line), and padding the slices to
// whole blocks costs little weight memory (the paper's fc1: 296 slices for 294 at 8 lanes, 320 at 32).
constexpr std::uint32_t kMaxLaneBlock = 8;
std::uint32_t laneBlockOf(const DeviceContext& device, const FullyConnectedTiling& t) {
    const std::uint32_t workgroup = t.workgroupSize ? t.workgroupSize : VKFACE_WG_FC;
    return std::max<std::uint32_t>(1, std::min({device.limits().subgroupSize, workgroup, kMaxLaneBlock}));
}

// Weight bytes of one output group (one invocation's outputs) over all input features, as padded (the slices to
// whole lane blocks).
std::uint64_t groupBytes(const FullyConnectedConfig& c, const FullyConnectedTiling& t, std::uint32_t laneBlock) {
    return std::uint64_t(t.kSteps) * ceilDiv(slicesOf(c, t), laneBlock) * laneBlock * t.words * 16;
}

} // namespace

std::uint64_t fullyConnectedGroupBytes(const FullyConnectedConfig& config, const FullyConnectedTiling& tiling,
                                       const DeviceContext& device) {
    return groupBytes(config, tiling, laneBlockOf(device, tiling));
}

FullyConnectedTiling fullyConnectedTiling(const FullyConnectedConfig& c, const DeviceContext& device) {
    FullyConnectedTiling t;
    // Rules measured on lavapipe (docs/benchmarks/from-code.md has the figures). Texel fetches of weights and
    // input; 4 words of weights per feature in fp32, 2 in the packed precisions, halved for a batch tile.
    t.texelWeights = true;
    t.words = c.precision == Precision::Fp32 ? 4 : 2;
    // Past 1024 inputs (what one subgroup covers), 128 features per invocation, unrolled: lavapipe keeps a
    // loop's accumulators in memory and blends each update with the loop's lane mask. Smaller layers keep 16,
    // looped, so that enough invocations share the work.
    t.kSteps = c.inFeatures > 1024 ? 128 : 16;
    t.unrollSteps = t.kSteps >= 64;
    // Four input features a fetch for those unrolled layers, but not in fp32, whose four weight words per
    // feature made it slower.
    t.vec4Input = t.unrollSteps && c.precision != Precision::Fp32;
    t.batchTile = c.maxBatch >= 4 ? 4 : 1;
    if (t.batchTile > 1) {
        t.words = std::max<std::uint32_t>(1, t.words / 2);
    }
    t.subgroupReduce = device.features().subgroupArithmetic && device.limits().subgroupSize <= VKFACE_WG_FC;
    // Lanes past the last slice do a whole share of the work (zero weights, in-bounds loads) to take part in the
    // subgroup sums, and each workgroup costs about two lanes' work more (its start, its share of the fused
    // sum), so the workgroup is the multiple of the subgroup, up to the default, that costs the fewest lanes for
    // the slices of an output group (the largest of those that tie).
    const std::uint32_t sub = std::max<std::uint32_t>(device.limits().subgroupSize, 1);
    const std::uint32_t slices = ceilDiv(c.inFeatures, t.kSteps);
    constexpr std::uint32_t kWorkgroupLanes = 2;
    t.workgroupSize = 0;
    std::uint32_t cheapest = ~0u;
    for (std::uint32_t wg = VKFACE_WG_FC; wg >= sub && wg % sub == 0; wg /= 2) {
        const std::uint32_t groups = ceilDiv(slices, wg), cost = groups * wg + groups * kWorkgroupLanes;
        if (cost < cheapest) {
            t.workgroupSize = wg, cheapest = cost;
        }
    }
    // A layer of up to 128 input features per lane of one subgroup (the paper's 1000 -> 1000 and 1000 -> 50)
    // is one subgroup per output group, summed in registers and finished in one pass: a second dispatch cost
    // more than such a layer.
    const std::uint32_t subgroup = device.limits().subgroupSize;
    if (t.subgroupReduce && t.batchTile == 1 && c.inFeatures <= subgroup * 128u) {
        t.kSteps = ceilDiv(c.inFeatures, subgroup);
        t.workgroupSize = subgroup;
    }
    return t;
}

std::uint32_t FullyConnected::outputsPerInvocation() const {
    return outputsPer(config_, tiling_);
}
std::uint32_t FullyConnected::slices() const {
    return slicesOf(config_, tiling_);
}

std::uint32_t FullyConnected::partials() const {
    if (!tiling_.subgroupReduce) {
        return slices();
    }
    const std::uint32_t wg = tiling_.workgroupSize;
    const std::uint32_t subgroupsPerGroup = ceilDiv(wg, device_->limits().subgroupSize);
    return ceilDiv(slices(), wg) * subgroupsPerGroup;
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
    VKFACE_CHECK(tiling.kSteps > 0 && tiling.words > 0 && tiling.batchTile > 0);
    FullyConnected op;
    op.device_ = &device;
    op.config_ = config;
    op.tiling_ = tiling;
    op.tiling_.subgroupReduce =
        tiling.subgroupReduce && device.features().subgroupArithmetic && device.limits().subgroupSize <= VKFACE_WG_FC;
    op.tiling_.workgroupSize = tiling.workgroupSize ? tiling.workgroupSize : VKFACE_WG_FC;
    VKFACE_CHECK(op.tiling_.workgroupSize <= device.limits().maxComputeWorkGroupInvocations);
    // A subgroup sum needs whole subgroups: a workgroup smaller than one would leave lanes undefined.
    if (op.tiling_.subgroupReduce && op.tiling_.workgroupSize % device.limits().subgroupSize != 0) {
        op.tiling_.subgroupReduce = false;
    }
    op.tiling_.texelInput = tiling.texelInput && texelViewFits(device, config.inFeatures);
    op.tiling_.vec4Input =
        tiling.vec4Input && op.tiling_.texelInput && config.inFeatures % 4 == 0 && tiling.kSteps % 4 == 0;
    op.name_ = name;
    op.laneBlock_ = laneBlockOf(device, op.tiling_);
    const FullyConnectedTiling& t = op.tiling_;

    const std::uint64_t limit = config.maxChunkBytes ? config.maxChunkBytes : device.limits().maxStorageBufferRange;
    const std::uint32_t groupsPerChunk = static_cast<std::uint32_t>(limit / groupBytes(config, t, op.laneBlock_));
    if (groupsPerChunk == 0) {
        return makeError(fmt::format("'{}': one output feature's {} input weights exceed the device's largest "
                                     "storage-buffer binding ({} bytes)",
                                     name, config.inFeatures, limit),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    const std::uint32_t featuresPerChunk = groupsPerChunk * op.outputsPerInvocation();
    const std::uint32_t totalGroups = ceilDiv(config.outFeatures, op.outputsPerInvocation());
    op.tiling_.texelWeights =
        tiling.texelWeights && TexelView::fits(device, std::uint64_t(std::min(groupsPerChunk, totalGroups)) *
                                                           groupBytes(config, t, op.laneBlock_));
    for (std::uint32_t begin = 0; begin < config.outFeatures; begin += featuresPerChunk) {
        Chunk chunk;
        chunk.featureBegin = begin;
        chunk.features = std::min(featuresPerChunk, config.outFeatures - begin);
        chunk.groups = ceilDiv(chunk.features, op.outputsPerInvocation());
        VKFACE_ASSIGN(chunk.pipeline, ComputePipeline::create(device, op.pipelineDesc(chunk, 0, t.vec4Input)));
        if (t.vec4Input) {
            VKFACE_ASSIGN(chunk.unalignedInput, ComputePipeline::create(device, op.pipelineDesc(chunk, 0, false)));
        }
        op.chunks_.push_back(std::move(chunk));
    }
    if (!op.onePass()) {
        Chunk all;
        all.features = config.outFeatures;
        VKFACE_ASSIGN(op.reduce_, ComputePipeline::create(device, op.pipelineDesc(all, 1, false)));
    }
    // With one partial sum per output it is never written, and without the fused sum the counters are not
    // used; the bindings still need buffers.
    const bool partialSums = op.partials() > 1;
    const std::uint64_t scratch =
        partialSums ? std::uint64_t(config.maxBatch) * op.partials() * config.outFeatures * 4 : 16;
    VKFACE_ASSIGN(op.scratch_, Buffer::create(device, scratch, kStorageUsage, MemoryUse::Device,
                                              fmt::format("{} partial sums", name)));
    const std::uint64_t counters =
        partialSums && t.fusedSum ? std::uint64_t(ceilDiv(config.maxBatch, t.batchTile)) * totalGroups * 4 : 16;
    VKFACE_ASSIGN(op.counters_, Buffer::create(device, counters, kStorageUsage, MemoryUse::Device,
                                               fmt::format("{} sum counters", name)));
    const std::vector<std::uint32_t> zeros(counters / 4, 0u);
    VKFACE_TRY(uploadBytes(device, op.counters_, 0, std::as_bytes(std::span(zeros))));
    return op;
}

PipelineDesc FullyConnected::pipelineDesc(const Chunk& chunk, std::uint32_t phase, bool vec4Input) const {
    const FullyConnectedConfig& config = config_;
    const FullyConnectedTiling& t = tiling_;
    // The second pass has one invocation per output, in workgroups of the default size.
    const std::uint32_t wg = phase == 0 ? t.workgroupSize : VKFACE_WG_FC;
    const kernels::FullyConnectedConstants constants{
        .K = config.inFeatures,
        .OUTPUTS = chunk.features,
        .FEATURES = config.outFeatures,
        .RELU = config.relu,
        .K_STEPS = t.kSteps,
        .WORDS = t.words,
        .BATCH_TILE = t.batchTile,
        .PHASE = phase,
        .WEIGHT_FORMAT = precisionInfo(config.precision).format,
        .SUBGROUP_REDUCE = t.subgroupReduce,
        .PARTIALS = partials(),
        .TEXEL_WEIGHTS = t.texelWeights,
        .TEXEL_INPUT = t.texelInput,
        .WG_SIZE = wg,
        .FUSED_SUM = phase == 0 && t.fusedSum && partials() > 1,
        .UNROLL_STEPS = phase == 0 && t.unrollSteps,
        .QUAD_ORDER = phase == 0 && t.vec4Input,
        .VEC4_INPUT = phase == 0 && vec4Input,
        .LANE_BLOCK = laneBlock_,
    };
    std::string label;
    if (phase == 1) {
        label = fmt::format("{} (sum)", name_);
    } else {
        label = chunk.featureBegin == 0 ? fmt::format("{} (fully_connected)", name_)
                                        : fmt::format("{} (from feature {})", name_, chunk.featureBegin);
        if (t.vec4Input && !vec4Input) {
            label += " (unaligned input)";
        }
    }
    using enum BindingKind;
    return {.kernel = t.subgroupReduce ? "fully_connected" : "fully_connected_plain",
            .constants = constants.values(),
            // input, weights, bias, output, partial sums, int8 scales, weight texels, input texels, sum counters
            .bindings = {StorageBuffer, StorageBuffer, StorageBuffer, StorageBuffer, StorageBuffer, StorageBuffer,
                         UniformTexelBuffer, UniformTexelBuffer, StorageBuffer},
            .pushBytes = sizeof(kernels::FullyConnectedParams),
            .name = std::move(label)};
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
    const std::uint32_t width = outputsPerInvocation(); // outputs of one group, held in `words` uvec4s
    const std::uint32_t S = slices(), steps = tiling_.kSteps, W = tiling_.words, L = laneBlock_;
    const std::uint32_t blocks = ceilDiv(S, L);

    std::vector<std::uint64_t> chunkBytes;
    std::uint64_t total = 0;
    for (const Chunk& chunk : chunks_) {
        chunkBytes.push_back(std::uint64_t(chunk.groups) * groupBytes(c, tiling_, laneBlock_));
        total += chunkBytes.back();
    }
    const std::uint64_t fullChunk = chunkBytes.front();
    VKFACE_ASSIGN(weights_, SplitBuffer::create(*device_, total, fullChunk, kStorageUsage, MemoryUse::Device,
                                                fmt::format("{} weights", name_), fullChunk));
    VKFACE_CHECK(weights_.chunkCount() == chunks_.size());
    weightTexels_.clear();
    if (tiling_.texelWeights) {
        for (std::size_t i = 0; i < chunks_.size(); ++i) {
            VKFACE_ASSIGN(TexelView view, TexelView::create(*device_, weights_.chunk(i), VK_FORMAT_R32G32B32A32_UINT,
                                                            fmt::format("{} weights [{}] (texels)", name_, i)));
            weightTexels_.push_back(std::move(view));
        }
    }

    // Layout [groups][slice blocks][kSteps][laneBlock][words] of uvec4 (slice s in block s / laneBlock), each
    // holding consecutive outputs of its group for input feature k = step * slices + slice (with vec4Input, in
    // quads: k = 4 * ((step / 4) * slices + slice) + step % 4); features past K, slices past the last and outputs
    // past the chunk have weight zero.
    std::vector<std::uint32_t> words;
    for (std::size_t i = 0; i < chunks_.size(); ++i) {
        const Chunk& chunk = chunks_[i];
        // Int8 stores q + 128: padding (features past K, outputs past the chunk) is q = 0 too.
        words.assign(chunkBytes[i] / 4, c.precision == Precision::Int8 ? 0x80808080u : 0u);
        for (std::uint32_t u = 0; u < steps; ++u) {
            for (std::uint32_t s = 0; s < S; ++s) {
                const std::uint32_t k = tiling_.vec4Input ? 4 * ((u / 4) * S + s) + u % 4 : u * S + s;
                if (k >= K) {
                    continue;
                }
                for (std::uint32_t o = 0; o < chunk.features; ++o) {
                    const std::uint32_t feature = chunk.featureBegin + o;
                    const std::uint32_t g = o / width, e = o % width; // e-th weight of the group's W uvec4s
                    const std::size_t uvec =
                        (((std::size_t(g) * blocks + s / L) * steps + u) * L + s % L) * W + e / (4 * perWord);
                    const std::uint32_t inUvec = e % (4 * perWord);
                    std::uint32_t& word = words[uvec * 4 + inUvec / perWord];
                    const std::uint32_t slot = inUvec % perWord;
                    const float w = weights[std::size_t(feature) * K + k];
                    switch (c.precision) {
                    case Precision::Fp32:
                        std::memcpy(&word, &w, 4);
                        break;
                    case Precision::Fp16:
                        word |= std::uint32_t(toHalf(w)) << (16 * slot);
                        break;
                    case Precision::Int8: {
                        const long q = std::lround(std::clamp(w / scales[feature], -127.0f, 127.0f));
                        word = (word & ~(0xffu << (8 * slot))) | (static_cast<std::uint32_t>(q + 128) << (8 * slot));
                        break;
                    }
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
    if (!tiling_.texelWeights) {
        // The kernel declares the texel binding whether or not it reads it, so it gets a valid view.
        VKFACE_ASSIGN(TexelView view, TexelView::create(*device_, bias_, VK_FORMAT_R32G32B32A32_UINT,
                                                        fmt::format("{} (unused texel binding)", name_)));
        weightTexels_.push_back(std::move(view));
    }
    VKFACE_ASSIGN(biasTexels_, TexelView::create(*device_, bias_, VK_FORMAT_R32G32B32A32_SFLOAT,
                                                 fmt::format("{} (unused input texel binding)", name_)));
    VKFACE_TRY(uploadBytes(*device_, bias_, 0, std::as_bytes(std::span(b))));
    VKFACE_ASSIGN(scales_, Buffer::create(*device_, scales.size() * 4, kStorageUsage, MemoryUse::Device,
                                          fmt::format("{} scales", name_)));
    return uploadBytes(*device_, scales_, 0, std::as_bytes(std::span(scales)));
}

const TexelView& FullyConnected::texels(std::size_t chunk) const {
    return weightTexels_[tiling_.texelWeights ? chunk : 0];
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
    const std::string shapes = toString(input.shape) + " -> " + toString(output.shape);
    const std::string kernel = fmt::format("fully_connected ({})", precisionInfo(config_.precision).name);
    // Read through a texel view, a batch is split into runs of items whose span fits one view (see Conv2d).
    const std::uint32_t perDispatch = tiling_.texelInput ? texelBatchRun(recorder.device(), input) : batch;
    for (std::uint32_t first = 0; first < batch; first += perDispatch) {
        const std::uint32_t n = std::min(perDispatch, batch - first);
        const TensorView inPart = input.items(first, n), outPart = output.items(first, n);
        const BoundView in = bindView(recorder.device(), inPart), out = bindView(recorder.device(), outPart);
        // Four features a fetch need the item's features 16-byte aligned in the view; else they come one by one.
        const bool vec4 = tiling_.vec4Input && inPart.offset % 4 == 0 && (n == 1 || inPart.batchStride % 4 == 0);
        const BoundView texels = tiling_.texelInput ? recorder.texelView(inPart, vec4) : in;
        // Without texel input the kernel's input texel binding is declared but not read: any float view.
        const BufferBinding inputTexels = tiling_.texelInput ? texels.binding : bind(biasTexels_);
        const std::uint32_t inOffset = tiling_.texelInput ? texels.view.offset : in.view.offset;
        const std::string suffix = n == batch ? "" : fmt::format(" (items {}-{})", first, first + n - 1);
        for (std::size_t i = 0; i < chunks_.size(); ++i) {
            const Chunk& chunk = chunks_[i];
            const kernels::FullyConnectedParams params{
                n, inOffset, input.batchStride, out.view.offset, output.batchStride, chunk.featureBegin};
            const BufferBinding buffers[] = {
                in.binding,    bind(weights_.chunk(i)), bind(bias_), out.binding,    bind(scratch_),
                bind(scales_), bind(this->texels(i)),   inputTexels, bind(counters_)};
            // The partial sums are written, and with the fused sum read back; the outputs written.
            const std::uint64_t partialBytes = partials() > 1 ? std::uint64_t(n) * partials() * chunk.features * 4 : 0;
            const std::uint64_t bytes = weights_.chunk(i).size() + std::uint64_t(n) * config_.inFeatures * 4 +
                                        partialBytes * (tiling_.fusedSum ? 2 : 1) +
                                        std::uint64_t(n) * chunk.features * 4;
            recorder.dispatch(
                tiling_.vec4Input && !vec4 ? chunk.unalignedInput : chunk.pipeline, buffers, params,
                Groups{ceilDiv(slices(), tiling_.workgroupSize), chunk.groups, ceilDiv(n, tiling_.batchTile)},
                {(chunks_.size() == 1 ? name_ : fmt::format("{} [{}]", name_, i)) + suffix, kernel, shapes,
                 2ull * n * config_.inFeatures * chunk.features, bytes});
        }
        if (onePass()) {
            if (partials() > 1 && first + n < batch) {
                recorder.computeBarrier(); // the next run reuses the partial sums and the counters
            }
            continue;
        }
        recorder.computeBarrier();
        const kernels::FullyConnectedParams params{n, inOffset, input.batchStride, out.view.offset, output.batchStride,
                                                   0};
        const BufferBinding buffers[] = {in.binding,     bind(weights_.chunk(0)), bind(bias_),           out.binding,
                                         bind(scratch_), bind(scales_),           bind(this->texels(0)), inputTexels,
                                         bind(counters_)};
        recorder.dispatch(reduce_, buffers, params, groupsFor(config_.outFeatures, VKFACE_WG_FC, n),
                          {name_ + " (sum)" + suffix, "fully_connected (sum)", shapes,
                           std::uint64_t(n) * config_.outFeatures * partials(),
                           std::uint64_t(n) * config_.outFeatures * (partials() + 1) * 4});
        if (first + n < batch) {
            recorder.computeBarrier(); // the next run's partial sums reuse the scratch buffer
        }
    }
}

} // namespace vkface::ops
