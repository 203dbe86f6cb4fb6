#include "engine/ops/conv2d.hpp"

#include "kernels/config.h"
#include "kernels/training.h"

#include <algorithm>
#include <bit>
#include <fmt/format.h>

namespace vkface::ops {

static_assert(kConv2dMaxInstances == VKFACE_CONV2D_MAX_INSTANCES);

namespace {
std::uint32_t outSize(std::uint32_t in, std::uint32_t padA, std::uint32_t padB, std::uint32_t kernel,
                      std::uint32_t dilation, std::uint32_t stride) {
    const std::int64_t span = std::int64_t(dilation) * (kernel - 1) + 1;
    const std::int64_t padded = std::int64_t(in) + padA + padB;
    return padded < span ? 0 : static_cast<std::uint32_t>((padded - span) / stride + 1);
}
} // namespace

std::uint32_t Conv2dConfig::outHeight() const {
    return outSize(inHeight, padTop, padBottom, kernelH, dilationH, strideH);
}
std::uint32_t Conv2dConfig::outWidth() const {
    return outSize(inWidth, padLeft, padRight, kernelW, dilationW, strideW);
}

Result<void> validate(const Conv2dConfig& c) {
    if (c.inChannels == 0 || c.outChannels == 0 || c.inHeight == 0 || c.inWidth == 0 || c.kernelH == 0 ||
        c.kernelW == 0 || c.strideH == 0 || c.strideW == 0 || c.dilationH == 0 || c.dilationW == 0) {
        return makeError("a convolution's channels, input size, kernel, stride and dilation must all be positive");
    }
    if (c.outHeight() == 0 || c.outWidth() == 0) {
        return makeError(fmt::format("a {}x{} kernel does not fit a {}x{} input with this padding", c.kernelH,
                                     c.kernelW, c.inHeight, c.inWidth));
    }
    if (c.weightSets == 0 || c.weightSets > VKFACE_CONV2D_MAX_INSTANCES) {
        return makeError(
            fmt::format("a convolution holds 1 to {} weight sets, not {}", VKFACE_CONV2D_MAX_INSTANCES, c.weightSets));
    }
    if (c.precision == Precision::Int8) {
        return makeError("a convolution stores its weights as fp32 or fp16; int8 is for fully connected layers");
    }
    if (c.poolH == 0 || c.poolW == 0 || c.resultHeight() == 0 || c.resultWidth() == 0) {
        return makeError(fmt::format("a fused {}x{} max pool does not fit the convolution's {}x{} output", c.poolH,
                                     c.poolW, c.outHeight(), c.outWidth()));
    }
    return {};
}

// Wide blocks: lavapipe fetches every texel through an out-of-line call that saves and restores the vector
// registers, so the more outputs each fetched row of inputs and weights feeds, the better, even past the
// registers. A row is cut into the fewest equal blocks (whole pool windows) of at most 14 columns with a pool
// (wider pooled blocks fell off) and 25 without, 8 channels a block (16 for an unpooled row of 16 or fewer, 4
// for a pooled one), never more channel groups than the layer has; rows unrolled only for narrow blocks over
// many input channels. Measured on lavapipe only (docs/benchmarks/from-code.md); GPUs may want narrower blocks.
Conv2dTiling conv2dTiling(const Conv2dConfig& config, const DeviceContext&) {
    const bool pooled = config.pooled();
    const std::uint32_t maxColumns = pooled ? 14 : 25;
    Conv2dTiling t;
    const std::uint32_t width = config.usedWidth(), poolW = config.poolW;
    if (width == 0 || poolW == 0) {
        return t; // a configuration create() refuses
    }
    const std::uint32_t blocks = (width + maxColumns - 1) / maxColumns;
    t.outputsPerRow = ((width + blocks - 1) / blocks + poolW - 1) / poolW * poolW;
    t.channelVec4s = std::min(width > 16 ? 2u : (pooled ? 1u : 4u), (config.outChannels + 3) / 4);
    t.unrollRows = config.inChannels > 4 && t.outputsPerRow < 8;
    return t;
}

namespace {
// The smallest multiple of the subgroup size that holds a channel group's invocations, up to the default.
std::uint32_t fitWorkgroup(std::uint64_t items, const DeviceContext& device) {
    const std::uint32_t subgroup = std::max<std::uint32_t>(device.limits().subgroupSize, 1);
    std::uint64_t size = (items + subgroup - 1) / subgroup * subgroup;
    return static_cast<std::uint32_t>(std::clamp<std::uint64_t>(size, subgroup, VKFACE_WG_CONV2D));
}

// Invocations per channel group: blocks of the convolution columns that feed the result, times its rows.
std::uint64_t itemsPerGroup(const Conv2dConfig& c, const Conv2dTiling& t) {
    return std::uint64_t((c.usedWidth() + t.outputsPerRow - 1) / t.outputsPerRow) * c.resultHeight();
}
} // namespace

Result<Conv2d> Conv2d::create(DeviceContext& device, const Conv2dConfig& config, std::string_view name) {
    return create(device, config, conv2dTiling(config, device), name);
}

Result<Conv2d> Conv2d::create(DeviceContext& device, const Conv2dConfig& config, const Conv2dTiling& tiling,
                              std::string_view name) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    VKFACE_CHECK(tiling.outputsPerRow > 0 && tiling.channelVec4s > 0);
    VKFACE_CHECK_MSG(tiling.outputsPerRow % config.poolW == 0, "a block of columns must hold whole pool windows");
    Conv2d op;
    op.device_ = &device;
    op.config_ = config;
    op.tiling_ = tiling;
    if (op.tiling_.workgroupSize == 0) {
        op.tiling_.workgroupSize = fitWorkgroup(itemsPerGroup(config, tiling), device);
    }
    VKFACE_CHECK(op.tiling_.workgroupSize <= device.limits().maxComputeWorkGroupInvocations);
    op.tiling_.texelWeights = tiling.texelWeights && TexelView::fits(device, op.packedWordCount() * 16);
    op.tiling_.texelInput = tiling.texelInput && texelViewFits(device, config.inputShape(1).elements());
    op.name_ = name;
    const Conv2dConfig& c = config;
    const kernels::Conv2dConstants constants{
        .C_IN = c.inChannels,
        .H_IN = c.inHeight,
        .W_IN = c.inWidth,
        .C_OUT = c.outChannels,
        .H_OUT = c.outHeight(),
        .W_OUT = c.outWidth(),
        .K_H = c.kernelH,
        .K_W = c.kernelW,
        .STRIDE_H = c.strideH,
        .STRIDE_W = c.strideW,
        .PAD_TOP = static_cast<std::int32_t>(c.padTop),
        .PAD_LEFT = static_cast<std::int32_t>(c.padLeft),
        .DIL_H = c.dilationH,
        .DIL_W = c.dilationW,
        .RELU = c.relu,
        .OX_BLOCK = tiling.outputsPerRow,
        .OC_VEC4 = tiling.channelVec4s,
        .WG_SIZE = op.tiling_.workgroupSize,
        .TEXEL_WEIGHTS = op.tiling_.texelWeights,
        .TEXEL_INPUT = op.tiling_.texelInput,
        .ROW_VEC4 = op.rowVec4(),
        .POOL_H = c.poolH,
        .POOL_W = c.poolW,
        .UNROLL_ROWS = tiling.unrollRows,
        .WEIGHT_FORMAT = precisionInfo(c.precision).format,
    };
    using enum BindingKind;
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "conv2d",
                                                   .constants = constants.values(),
                                                   // input, weights, bias, output, weight texels, input texels
                                                   .bindings = {StorageBuffer, StorageBuffer, StorageBuffer,
                                                                StorageBuffer, UniformTexelBuffer, UniformTexelBuffer},
                                                   .pushBytes = sizeof(kernels::Conv2dParams),
                                                   .name = fmt::format("{} (conv2d)", name)}));
    return op;
}

Result<void> Conv2d::upload(std::span<const float> weights, std::span<const float> bias) {
    const Conv2dConfig& c = config_;
    const std::size_t taps = std::size_t(c.inChannels) * c.kernelH * c.kernelW;
    const std::size_t perSet = std::size_t(c.outChannels) * taps;
    if (weights.size() != perSet * c.weightSets) {
        const std::string sets = c.weightSets > 1 ? fmt::format("{} sets of ", c.weightSets) : std::string();
        return makeError(fmt::format("'{}': {} weights given, {} expected ({}{}x{}x{}x{})", name_, weights.size(),
                                     perSet * c.weightSets, sets, c.outChannels, c.inChannels, c.kernelH, c.kernelW));
    }
    if (!bias.empty() && bias.size() != std::size_t(c.outChannels) * c.weightSets) {
        return makeError(fmt::format("'{}': {} bias values given, {} expected ({} per set)", name_, bias.size(),
                                     std::size_t(c.outChannels) * c.weightSets, c.outChannels));
    }
    // Per set: [channel groups][Cin][KH][rowWords()] 16-byte words (conv2d.comp). A kernel row's words hold its
    // KW x channelVec4s vec4s of four output channels in [kw][v] order: one vec4 of floats per word, or (fp16)
    // two of halves, each 32-bit word two channels' halves, low first. Channels past outChannels are zero.
    const bool half = c.precision == Precision::Fp16;
    const std::uint32_t vec4s = tiling_.channelVec4s, perWord = half ? 2 : 1, rowWords = this->rowWords();
    const std::uint32_t groups = paddedOutChannels() / (4 * vec4s);
    const std::size_t packedPerSet = packedWordCount() / c.weightSets * 4;
    std::vector<std::uint32_t> packed(packedWordCount() * 4, 0u);
    std::vector<float> paddedBias(std::size_t(paddedOutChannels()) * c.weightSets, 0.0f);
    for (std::uint32_t set = 0; set < c.weightSets; ++set) {
        const float* w = weights.data() + set * perSet;
        std::uint32_t* out = packed.data() + set * packedPerSet;
        for (std::uint32_t g = 0; g < groups; ++g) {
            for (std::uint32_t ci = 0; ci < c.inChannels; ++ci) {
                for (std::uint32_t kh = 0; kh < c.kernelH; ++kh) {
                    std::uint32_t* row = out + ((std::size_t(g) * c.inChannels + ci) * c.kernelH + kh) * rowWords * 4;
                    for (std::uint32_t f = 0; f < c.kernelW * vec4s; ++f) {
                        const std::uint32_t kw = f / vec4s, v = f % vec4s;
                        const std::size_t tap = (std::size_t(ci) * c.kernelH + kh) * c.kernelW + kw;
                        auto at = [&](std::uint32_t channel) {
                            const std::uint32_t o = (g * vec4s + v) * 4 + channel;
                            return o < c.outChannels ? w[o * taps + tap] : 0.0f;
                        };
                        std::uint32_t* word = row + std::size_t(f / perWord) * 4;
                        for (std::uint32_t channel = 0; channel < 4; ++channel) {
                            if (half) {
                                word[2 * (f % perWord) + channel / 2] |= std::uint32_t(toHalf(at(channel)))
                                                                         << (16 * (channel % 2));
                            } else {
                                word[channel] = std::bit_cast<std::uint32_t>(at(channel));
                            }
                        }
                    }
                }
            }
        }
        if (!bias.empty()) {
            std::copy_n(bias.begin() + std::ptrdiff_t(set) * c.outChannels, c.outChannels,
                        paddedBias.begin() + std::ptrdiff_t(set) * paddedOutChannels());
        }
    }

    VKFACE_ASSIGN(weights_, Buffer::create(*device_, packed.size() * 4, kStorageUsage, MemoryUse::Device,
                                           fmt::format("{} weights", name_)));
    VKFACE_ASSIGN(bias_, Buffer::create(*device_, paddedBias.size() * 4, kStorageUsage, MemoryUse::Device,
                                        fmt::format("{} bias", name_)));
    // The kernel declares the texel binding whether or not it reads it, so it always gets a valid view.
    VKFACE_ASSIGN(weightTexels_,
                  TexelView::create(*device_, tiling_.texelWeights ? weights_ : bias_, VK_FORMAT_R32G32B32A32_UINT,
                                    fmt::format("{} weights (texels)", name_)));
    if (!tiling_.texelInput) {
        VKFACE_ASSIGN(placeholder_, TexelView::create(*device_, bias_, VK_FORMAT_R32G32B32A32_SFLOAT,
                                                      fmt::format("{} input texels (not read)", name_)));
    }
    VKFACE_TRY(uploadBytes(*device_, weights_, 0, std::as_bytes(std::span(packed))));
    return uploadBytes(*device_, bias_, 0, std::as_bytes(std::span(paddedBias)));
}

Result<void> Conv2d::allocateDeviceWeights(WeightSource source) {
    const Conv2dConfig& c = config_;
    if (c.precision != Precision::Fp32) {
        return makeError(fmt::format("'{}': weights packed on the device are fp32", name_));
    }
    const std::size_t taps = std::size_t(c.inChannels) * c.kernelH * c.kernelW;
    VKFACE_TRY(upload(std::vector<float>(std::size_t(c.outChannels) * taps * c.weightSets, 0.0f),
                      std::vector<float>(std::size_t(c.outChannels) * c.weightSets, 0.0f)));
    const bool flipped = source == WeightSource::InputGradient;
    const kernels::Conv2dPackConstants constants{
        .C_IN = c.inChannels,
        .C_OUT = c.outChannels,
        .K_H = c.kernelH,
        .K_W = c.kernelW,
        .OC_VEC4 = tiling_.channelVec4s,
        .PADDED_OUT = paddedOutChannels(),
        .LAYOUT = flipped ? std::uint32_t(VKFACE_CONV2D_PACK_FLIPPED) : std::uint32_t(VKFACE_CONV2D_PACK_OIHW),
        .HAS_BIAS = !flipped,
    };
    VKFACE_ASSIGN(pack_, ComputePipeline::create(*device_, {.kernel = "conv2d_pack",
                                                            .constants = constants.values(),
                                                            .bindings = storageBindings(4),
                                                            .pushBytes = sizeof(kernels::Conv2dPackParams),
                                                            .name = fmt::format("{} (conv2d_pack)", name_)}));
    return {};
}

void Conv2d::recordUpload(Recorder& recorder, std::uint32_t set, const TensorView& weights,
                          const std::optional<TensorView>& bias) const {
    VKFACE_CHECK_MSG(pack_.pipeline() != VK_NULL_HANDLE, "Conv2d::recordUpload without allocateDeviceWeights");
    const Conv2dConfig& c = config_;
    VKFACE_CHECK(set < c.weightSets);
    VKFACE_CHECK(weights.shape.elements() == std::uint64_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW);
    VKFACE_CHECK(!bias || bias->shape.elements() == c.outChannels);
    DeviceContext& device = recorder.device();
    const BoundView w = bindView(device, weights);
    const BoundView b = bias ? bindView(device, *bias) : w;
    const std::uint32_t setFloats = static_cast<std::uint32_t>(packedWordCount() / c.weightSets * 4);
    const kernels::Conv2dPackParams params{.weightsIn = w.view.offset,
                                           .biasIn = b.view.offset,
                                           .weightsOut = set * setFloats,
                                           .biasOut = set * paddedOutChannels()};
    const BufferBinding buffers[] = {w.binding, b.binding, bind(weights_), bind(bias_)};
    const std::uint32_t words = setFloats + paddedOutChannels();
    recorder.dispatch(pack_, buffers, params, groupsFor(words, VKFACE_WG_TRAIN),
                      {name_, "conv2d_pack", toString(weights.shape), 0, (weights.shape.elements() + words) * 4});
}

bool Conv2d::rowVec4() const {
    const Conv2dConfig& c = config_;
    return tiling_.texelInput && c.strideW == 1 && c.dilationW == 1;
}

std::uint32_t Conv2d::paddedOutChannels() const {
    const std::uint32_t perGroup = 4 * tiling_.channelVec4s;
    return (config_.outChannels + perGroup - 1) / perGroup * perGroup;
}

std::uint32_t Conv2d::rowWords() const {
    const std::uint32_t perWord = config_.precision == Precision::Fp16 ? 2 : 1;
    return (config_.kernelW * tiling_.channelVec4s + perWord - 1) / perWord;
}

std::size_t Conv2d::packedWordCount() const {
    const Conv2dConfig& c = config_;
    const std::size_t groups = paddedOutChannels() / (4 * tiling_.channelVec4s);
    return groups * c.inChannels * c.kernelH * rowWords() * c.weightSets;
}

std::uint64_t Conv2d::flops(std::uint32_t batch) const {
    const Conv2dConfig& c = config_;
    return 2ull * batch * c.outChannels * c.usedHeight() * c.usedWidth() * c.inChannels * c.kernelH * c.kernelW;
}

namespace {
// What items [first, first + count) of every instance's view (`get`: its input or output) span, as one flat
// view of their buffer.
template <class Get>
TensorView spanOf(std::span<const Conv2d::Instance> instances, Get get, std::uint32_t first, std::uint32_t count) {
    TensorView span = get(instances[0]);
    std::uint64_t begin = ~0ull, end = 0;
    for (const Conv2d::Instance& i : instances) {
        const TensorView v = get(i).items(first, count);
        begin = std::min<std::uint64_t>(begin, v.offset);
        end = std::max<std::uint64_t>(end, v.offset + std::uint64_t(count - 1) * v.batchStride + v.shape.perItem());
    }
    span.offset = static_cast<std::uint32_t>(begin);
    span.shape = {1, static_cast<std::uint32_t>(end - begin), 1, 1};
    span.batchStride = span.shape.c;
    return span;
}

// Whether two views share an element. Items of the same stride (slices of one concatenation, interleaved
// item by item) are compared exactly; other views by the hull of their items.
bool viewsOverlap(const TensorView& a, const TensorView& b) {
    if (a.buffer != b.buffer) {
        return false;
    }
    const std::int64_t n = std::max(a.shape.n, b.shape.n);
    const std::int64_t pa = static_cast<std::int64_t>(a.shape.perItem()),
                       pb = static_cast<std::int64_t>(b.shape.perItem());
    if (a.batchStride == b.batchStride || n == 1) {
        // Item i of a and item j of b meet where -pb < d + (i - j) * stride < pa, d = b.offset - a.offset.
        const std::int64_t d = std::int64_t(b.offset) - std::int64_t(a.offset), stride = a.batchStride;
        for (std::int64_t k = -(n - 1); k <= n - 1; ++k) {
            const std::int64_t at = d - k * stride;
            if (-pb < at && at < pa) {
                return true;
            }
            if (stride == 0) {
                break;
            }
        }
        return false;
    }
    const std::int64_t aEnd = a.offset + std::int64_t(a.shape.n - 1) * a.batchStride + pa;
    const std::int64_t bEnd = b.offset + std::int64_t(b.shape.n - 1) * b.batchStride + pb;
    return std::int64_t(a.offset) < bEnd && std::int64_t(b.offset) < aEnd;
}

const TensorView& inputOf(const Conv2d::Instance& i) {
    return i.input;
}
const TensorView& outputOf(const Conv2d::Instance& i) {
    return i.output;
}
} // namespace

void Conv2d::record(Recorder& recorder, const TensorView& input, const TensorView& output) const {
    const Instance one{input, output, 0};
    recordGroup(recorder, {&one, 1});
}

void Conv2d::record(Recorder& recorder, std::span<const Instance> instances) const {
    const DeviceContext& device = recorder.device();
    auto joins = [&](const std::vector<Instance>& group, const Instance& i) {
        const Instance& g = group.front();
        if (group.size() >= VKFACE_CONV2D_MAX_INSTANCES || i.input.buffer != g.input.buffer ||
            i.output.buffer != g.output.buffer || i.input.shape != g.input.shape ||
            i.input.batchStride != g.input.batchStride || i.output.batchStride != g.output.batchStride) {
            return false;
        }
        std::vector<Instance> joined = group;
        joined.push_back(i);
        const std::uint32_t n = g.input.shape.n;
        const TensorView in = spanOf(std::span<const Instance>(joined), inputOf, 0, n);
        const TensorView out = spanOf(std::span<const Instance>(joined), outputOf, 0, n);
        const std::uint64_t limit = device.limits().maxStorageBufferRange;
        return in.shape.elements() * 4 + 64 <= limit && out.shape.elements() * 4 + 64 <= limit &&
               (!tiling_.texelInput || texelViewFits(device, in.shape.elements()));
    };
    std::vector<std::vector<Instance>> groups;
    for (const Instance& i : instances) {
        auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return joins(g, i); });
        if (it == groups.end()) {
            groups.push_back({i});
        } else {
            it->push_back(i);
        }
    }
    for (const std::vector<Instance>& g : groups) {
        recordGroup(recorder, g);
    }
}

void Conv2d::recordGroup(Recorder& recorder, std::span<const Instance> instances) const {
    VKFACE_CHECK_MSG(weights_, "Conv2d::record before upload");
    VKFACE_CHECK(!instances.empty() && instances.size() <= VKFACE_CONV2D_MAX_INSTANCES);
    const Conv2dConfig& c = config_;
    const TensorView& input = instances[0].input;
    const TensorView& output = instances[0].output;
    const std::uint32_t batch = input.shape.n;
    for (const Instance& i : instances) {
        VKFACE_CHECK(i.input.shape == c.inputShape(batch));
        VKFACE_CHECK(i.output.shape == c.outputShape(batch));
        VKFACE_CHECK(i.input.fitsBuffer() && i.output.fitsBuffer());
        VKFACE_CHECK_MSG(i.weightSet < c.weightSets, "a convolution instance names a weight set the op lacks");
    }
    const std::uint32_t groups = (c.outChannels + 4 * tiling_.channelVec4s - 1) / (4 * tiling_.channelVec4s);
    const std::uint64_t items = itemsPerGroup(c, tiling_);
    const std::uint32_t count = static_cast<std::uint32_t>(instances.size());
    const std::string shapes = toString(input.shape) + " -> " + toString(output.shape) +
                               (count > 1 ? fmt::format(", x{}", count) : std::string());
    // No instance may write what another reads or writes: they run in any order within the dispatch.
    for (const Instance& a : instances) {
        for (const Instance& b : instances) {
            VKFACE_CHECK_MSG(&a == &b || (!viewsOverlap(a.output, b.input) && !viewsOverlap(a.output, b.output)),
                             "convolution instances of one dispatch overlap");
        }
    }
    // Read through a texel view, a batch is split into runs of items whose span fits one view (a few items
    // on a device with the spec's smallest texel buffers; the whole batch elsewhere): one dispatch each.
    // Instances share a dispatch only where all of them fit one view (record() groups them so).
    const std::uint32_t perDispatch =
        tiling_.texelInput && count == 1 ? texelBatchRun(recorder.device(), input) : batch;
    for (std::uint32_t first = 0; first < batch; first += perDispatch) {
        const std::uint32_t n = std::min(perDispatch, batch - first);
        const TensorView inPart = spanOf(instances, inputOf, first, n), outPart = spanOf(instances, outputOf, first, n);
        const BoundView in = bindView(recorder.device(), inPart), out = bindView(recorder.device(), outPart);
        BoundView texels = in;
        if (tiling_.texelInput) {
            texels = recorder.texelView(inPart, rowVec4());
        } else {
            texels.binding = bind(placeholder_); // declared by the kernel, not read
        }
        // Offsets relative to the bindings: each instance's first item, from the span's start.
        kernels::Conv2dParams params{n, input.batchStride, output.batchStride, count, {}, {}, {}};
        const std::uint32_t inBase = tiling_.texelInput ? texels.view.offset : in.view.offset;
        std::uint64_t bytes = 0;
        std::uint32_t setsRead = 0; // a bit per weight set
        for (std::uint32_t i = 0; i < count; ++i) {
            if (!(setsRead & (1u << instances[i].weightSet))) {
                setsRead |= 1u << instances[i].weightSet;
                bytes += (weights_.size() + bias_.size()) / c.weightSets;
            }
            const TensorView a = instances[i].input.items(first, n), b = instances[i].output.items(first, n);
            params.inOffset[i] = inBase + (a.offset - inPart.offset);
            params.outOffset[i] = out.view.offset + (b.offset - outPart.offset);
            params.weightSet[i] = instances[i].weightSet;
            bytes += (a.shape.elements() + b.shape.elements()) * 4;
        }
        const BufferBinding buffers[] = {in.binding,  bind(weights_),      bind(bias_),
                                         out.binding, bind(weightTexels_), texels.binding};
        recorder.dispatch(pipeline_, buffers, params, groupsFor(items, tiling_.workgroupSize, count * n * groups),
                          {name_, c.pooled() ? "conv2d+maxpool" : "conv2d", shapes, flops(n) * count, bytes});
    }
}

} // namespace vkface::ops
