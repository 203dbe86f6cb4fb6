#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::plan::detail {

namespace {

constexpr const char* kSupported =
    "Conv, MaxPool, Gemm, MatMul, Add, Mul, Relu, Sigmoid, Flatten, Reshape, Concat, Identity, Dropout";

// ONNX auto_pad: the padding SAME_* adds so that out = ceil(in / stride).
void autoPad(const std::string& mode, std::uint32_t in, std::uint32_t k, std::uint32_t s, std::uint32_t d,
             std::uint32_t& begin, std::uint32_t& end) {
    if (mode == "VALID") {
        begin = end = 0;
        return;
    }
    const std::int64_t out = (std::int64_t(in) + s - 1) / s;
    const std::int64_t total = std::max<std::int64_t>((out - 1) * s + std::int64_t(d) * (k - 1) + 1 - in, 0);
    const std::uint32_t small = static_cast<std::uint32_t>(total / 2),
                        large = static_cast<std::uint32_t>(total - total / 2);
    begin = mode == "SAME_LOWER" ? large : small;
    end = mode == "SAME_LOWER" ? small : large;
}

struct Window {
    std::uint32_t kh, kw, sh = 1, sw = 1, dh = 1, dw = 1, pt = 0, pl = 0, pb = 0, pr = 0;
};

Result<Window> readWindow(const Node& n, std::uint32_t inH, std::uint32_t inW, Dims kernel) {
    Window w;
    VKFACE_ASSIGN(Dims strides, n.getInts("strides", {1, 1}));
    VKFACE_ASSIGN(Dims dilations, n.getInts("dilations", {1, 1}));
    VKFACE_ASSIGN(Dims pads, n.getInts("pads", {0, 0, 0, 0}));
    VKFACE_ASSIGN(std::string mode, n.getString("auto_pad", "NOTSET"));
    if (kernel.size() != 2 || strides.size() != 2 || dilations.size() != 2 || pads.size() != 4) {
        return nodeError(n, "only 2-D windows are supported (kernel_shape, strides, dilations of 2, pads of 4)");
    }
    for (std::int64_t v : kernel) {
        if (v <= 0 || v > 4096) {
            return nodeError(n, fmt::format("kernel size {} is out of range", v));
        }
    }
    for (std::int64_t v : strides) {
        if (v <= 0 || v > 4096) {
            return nodeError(n, fmt::format("stride {} is out of range", v));
        }
    }
    for (std::int64_t v : dilations) {
        if (v <= 0 || v > 4096) {
            return nodeError(n, fmt::format("dilation {} is out of range", v));
        }
    }
    for (std::int64_t v : pads) {
        if (v < 0 || v > 4096) {
            return nodeError(n, fmt::format("padding {} is out of range", v));
        }
    }
    auto u = [](std::int64_t v) { return static_cast<std::uint32_t>(v); };
    w.kh = u(kernel[0]), w.kw = u(kernel[1]), w.sh = u(strides[0]), w.sw = u(strides[1]);
    w.dh = u(dilations[0]), w.dw = u(dilations[1]);
    if (mode == "NOTSET") {
        w.pt = u(pads[0]), w.pl = u(pads[1]), w.pb = u(pads[2]), w.pr = u(pads[3]);
    } else if (mode == "VALID" || mode == "SAME_UPPER" || mode == "SAME_LOWER") {
        autoPad(mode, inH, w.kh, w.sh, w.dh, w.pt, w.pb);
        autoPad(mode, inW, w.kw, w.sw, w.dw, w.pl, w.pr);
    } else {
        return nodeError(n, fmt::format("auto_pad '{}' is not an ONNX padding mode", mode));
    }
    return w;
}

} // namespace

std::uint64_t product(const Dims& d, std::size_t from) {
    std::uint64_t p = 1;
    for (std::size_t i = from; i < d.size(); ++i) {
        p *= static_cast<std::uint64_t>(d[i]);
    }
    return p;
}

std::string dimsText(const Dims& d) {
    std::string s = "[";
    for (std::size_t i = 0; i < d.size(); ++i) {
        s += (i ? "x" : "") + std::to_string(d[i]);
    }
    return s + "]";
}

Error nodeError(const Node& n, const std::string& what) {
    return makeError(fmt::format("node '{}' ({}): {}", n.name, n.op, what));
}

Result<void> Builder::lower(const Node& n, std::size_t) {
    if (n.op == "Conv") {
        return lowerConv(n);
    }
    if (n.op == "MaxPool") {
        return lowerPool(n);
    }
    if (n.op == "Gemm") {
        return lowerGemm(n);
    }
    if (n.op == "MatMul") {
        return lowerMatMul(n);
    }
    if (n.op == "Add" || n.op == "Mul") {
        return lowerBinary(n);
    }
    if (n.op == "Concat") {
        return lowerConcat(n);
    }
    if (n.op == "Flatten" || n.op == "Reshape") {
        return lowerReshape(n);
    }
    if (n.op == "Identity" || n.op == "Dropout") {
        if (n.outputs.size() > 1 && uses_.count(n.outputs[1])) {
            return nodeError(n, "the dropout mask output is not supported");
        }
        VKFACE_ASSIGN(int in, valueOf(n, 0));
        return alias(n, in, value(in).dims);
    }
    if (n.op == "Relu" || n.op == "Sigmoid") {
        VKFACE_ASSIGN(int in, valueOf(n, 0));
        Step s;
        s.kind = StepKind::Activation;
        s.name = n.name;
        s.activation = n.op == "Relu" ? ops::ActivationKind::Relu : ops::ActivationKind::Sigmoid;
        s.inputs = {in};
        // In place when nothing else reads the input and it is not a graph input.
        const bool inPlace = soleConsumer(n.inputs[0]) == &n && plan_.roots[value(in).root].kind == RootKind::Arena;
        VKFACE_ASSIGN(s.output, addValue(n.outputs[0], value(in).dims, inPlace ? value(in).root : -1,
                                         inPlace ? value(in).itemOffset : 0));
        pushStep(std::move(s));
        lowered_.insert(n.name);
        return {};
    }
    return makeError(
        fmt::format("node '{}': the op '{}' is not supported by vkface (supported: {})", n.name, n.op, kSupported));
}

Result<void> Builder::lowerConv(const Node& n) {
    VKFACE_ASSIGN(int in, valueOf(n, 0));
    const Value& x = value(in);
    const TensorData* w = n.inputs.size() > 1 ? initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 4) {
        return nodeError(n, "the weights must be a constant 4-D tensor [out, in, kh, kw]");
    }
    if (x.dims.size() != 4) {
        return nodeError(n, fmt::format("the input must be 4-D (NCHW), not {}", dimsText(x.dims)));
    }
    VKFACE_ASSIGN(std::int64_t group, n.getInt("group", 1));
    if (group != 1) {
        return nodeError(n, fmt::format("group={} (grouped or depthwise convolution) is not supported", group));
    }
    if (w->dims[1] != x.dims[1]) {
        return nodeError(n, fmt::format("weights {} do not fit an input of {} channels", dimsText(w->dims), x.dims[1]));
    }
    VKFACE_ASSIGN(Dims kernel, n.getInts("kernel_shape", {w->dims[2], w->dims[3]}));
    if (kernel.size() != 2 || kernel[0] != w->dims[2] || kernel[1] != w->dims[3]) {
        return nodeError(n, "kernel_shape does not match the weights");
    }
    VKFACE_ASSIGN(Window win, readWindow(n, x.shape.h, x.shape.w, kernel));
    Step s;
    s.kind = StepKind::Conv2d;
    s.name = n.name;
    s.inputs = {in};
    s.weights = n.inputs[1];
    if (n.inputs.size() > 2 && !n.inputs[2].empty()) {
        const TensorData* b = initializer(n.inputs[2]);
        if (!b || b->isInteger || b->elements() != static_cast<std::uint64_t>(w->dims[0])) {
            return nodeError(n, "the bias must be a constant of one value per output channel");
        }
        s.bias = n.inputs[2];
    }
    ops::Conv2dConfig& c = s.conv;
    c.inChannels = x.shape.c, c.inHeight = x.shape.h, c.inWidth = x.shape.w;
    c.outChannels = static_cast<std::uint32_t>(w->dims[0]);
    c.kernelH = win.kh, c.kernelW = win.kw, c.strideH = win.sh, c.strideW = win.sw;
    c.dilationH = win.dh, c.dilationW = win.dw;
    c.padTop = win.pt, c.padLeft = win.pl, c.padBottom = win.pb, c.padRight = win.pr;
    if (Result<void> valid = ops::validate(c); !valid) {
        return nodeError(n, valid.error().message);
    }
    std::string outName = n.outputs[0];
    fuseRelu(n.outputs[0], s, outName);
    VKFACE_TRY(fusePool(outName, s, outName));
    VKFACE_ASSIGN(s.output, addValue(outName, {plan_.batch, c.outChannels, c.resultHeight(), c.resultWidth()}, -1, 0));
    if (outName != n.outputs[0] && !c.pooled()) {
        ids_[n.outputs[0]] = s.output; // nothing else reads the pre-ReLU tensor
    }
    pushStep(std::move(s));
    lowered_.insert(n.name);
    return {};
}

// Folds a following MaxPool into the convolution `step` when the pool is the tensor's only reader and its
// windows tile the output: window = stride, no padding or dilation, and floor mode (or sizes that divide).
Result<void> Builder::fusePool(const std::string& tensor, Step& step, std::string& outputName) {
    const Node* next = soleConsumer(tensor);
    if (!next || next->op != "MaxPool" || next->outputs.size() != 1) {
        return {};
    }
    ops::Conv2dConfig& c = step.conv;
    VKFACE_ASSIGN(Dims kernel, next->getInts("kernel_shape", {}));
    VKFACE_ASSIGN(std::int64_t order, next->getInt("storage_order", 0));
    VKFACE_ASSIGN(std::int64_t ceilMode, next->getInt("ceil_mode", 0));
    Result<Window> win = readWindow(*next, c.outHeight(), c.outWidth(), kernel);
    if (!win || order != 0) {
        return {}; // lowered on its own, which reports what is wrong
    }
    const Window& w = *win;
    const bool tiles = w.kh == w.sh && w.kw == w.sw && w.dh == 1 && w.dw == 1 && w.pt + w.pl + w.pb + w.pr == 0;
    const bool exact = c.outHeight() % w.kh == 0 && c.outWidth() % w.kw == 0;
    // Wider windows would need wider column blocks per invocation than the kernel's registers hold.
    if (!tiles || (ceilMode != 0 && !exact) || w.kh > c.outHeight() || w.kw > c.outWidth() || w.kw > 8) {
        return {};
    }
    c.poolH = w.kh, c.poolW = w.kw;
    step.fused += (step.fused.empty() ? "" : ",") + next->name;
    fusedAway_.insert(next->name);
    outputName = next->outputs[0];
    return {};
}

Result<void> Builder::lowerPool(const Node& n) {
    VKFACE_ASSIGN(int in, valueOf(n, 0));
    const Value& x = value(in);
    if (x.dims.size() != 4) {
        return nodeError(n, fmt::format("the input must be 4-D (NCHW), not {}", dimsText(x.dims)));
    }
    if (n.outputs.size() > 1) {
        return nodeError(n, "the Indices output is not supported");
    }
    VKFACE_ASSIGN(std::int64_t order, n.getInt("storage_order", 0));
    VKFACE_ASSIGN(std::int64_t ceilMode, n.getInt("ceil_mode", 0));
    if (order != 0) {
        return nodeError(n, "storage_order=1 is not supported");
    }
    VKFACE_ASSIGN(Dims kernel, n.getInts("kernel_shape", {}));
    VKFACE_ASSIGN(Window win, readWindow(n, x.shape.h, x.shape.w, kernel));
    Step s;
    s.kind = StepKind::MaxPool2d;
    s.name = n.name;
    s.inputs = {in};
    ops::MaxPool2dConfig& c = s.pool;
    c.channels = x.shape.c, c.inHeight = x.shape.h, c.inWidth = x.shape.w;
    c.kernelH = win.kh, c.kernelW = win.kw, c.strideH = win.sh, c.strideW = win.sw;
    c.dilationH = win.dh, c.dilationW = win.dw;
    c.padTop = win.pt, c.padLeft = win.pl, c.padBottom = win.pb, c.padRight = win.pr;
    c.ceilMode = ceilMode != 0;
    if (Result<void> valid = ops::validate(c); !valid) {
        return nodeError(n, valid.error().message);
    }
    VKFACE_ASSIGN(s.output, addValue(n.outputs[0], {plan_.batch, c.channels, c.outHeight(), c.outWidth()}, -1, 0));
    pushStep(std::move(s));
    lowered_.insert(n.name);
    return {};
}

Result<void> Builder::lowerGemm(const Node& n) {
    VKFACE_ASSIGN(int in, valueOf(n, 0));
    const Value& x = value(in);
    VKFACE_ASSIGN(std::int64_t transA, n.getInt("transA", 0));
    VKFACE_ASSIGN(std::int64_t transB, n.getInt("transB", 0));
    VKFACE_ASSIGN(float alpha, n.getFloat("alpha", 1.0f));
    VKFACE_ASSIGN(float beta, n.getFloat("beta", 1.0f));
    if (transA != 0) {
        return nodeError(n, "transA=1 is not supported (the first input is the batch of row vectors)");
    }
    if (x.dims.size() != 2) {
        return nodeError(
            n, fmt::format("the input must be 2-D [batch, features], not {}; add a Flatten", dimsText(x.dims)));
    }
    const TensorData* w = n.inputs.size() > 1 ? initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 2) {
        return nodeError(n, "the second input must be a constant 2-D weight matrix");
    }
    const std::int64_t k = transB ? w->dims[1] : w->dims[0];
    const std::int64_t o = transB ? w->dims[0] : w->dims[1];
    if (k != x.dims[1]) {
        return nodeError(n, fmt::format("weights {} (transB={}) do not fit {} input features", dimsText(w->dims),
                                        transB, x.dims[1]));
    }
    Step s;
    s.kind = StepKind::FullyConnected;
    s.name = n.name;
    s.inputs = {in};
    s.inFeatures = static_cast<std::uint32_t>(k), s.outFeatures = static_cast<std::uint32_t>(o);
    s.weights = n.inputs[1];
    s.transposeWeights = transB == 0;
    if (auto order = featureOrder_.find(in); order != featureOrder_.end()) {
        s.inputOrder = order->second;
    }
    s.weightScale = alpha;
    if (n.inputs.size() > 2 && !n.inputs[2].empty()) {
        const TensorData* c = initializer(n.inputs[2]);
        if (!c || c->isInteger || (c->elements() != static_cast<std::uint64_t>(o) && c->elements() != 1)) {
            return nodeError(n, "the bias (C) must be a constant of one value per output, or one value");
        }
        s.bias = n.inputs[2];
        s.biasScale = beta;
    }
    std::string outName = n.outputs[0];
    fuseRelu(n.outputs[0], s, outName);
    VKFACE_ASSIGN(s.output, addValue(outName, {plan_.batch, o}, -1, 0));
    ids_[n.outputs[0]] = s.output;
    pushStep(std::move(s));
    lowered_.insert(n.name);
    return {};
}

Result<void> Builder::lowerMatMul(const Node& n) {
    VKFACE_ASSIGN(int in, valueOf(n, 0));
    const Value& x = value(in);
    const TensorData* w = n.inputs.size() > 1 ? initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 2 || x.dims.size() != 2 || w->dims[0] != x.dims[1]) {
        return nodeError(n, "only [batch, K] x constant [K, N] products are supported");
    }
    Step s;
    s.kind = StepKind::FullyConnected;
    s.name = n.name;
    s.inputs = {in};
    s.inFeatures = static_cast<std::uint32_t>(w->dims[0]), s.outFeatures = static_cast<std::uint32_t>(w->dims[1]);
    s.weights = n.inputs[1];
    s.transposeWeights = true;
    if (auto order = featureOrder_.find(in); order != featureOrder_.end()) {
        s.inputOrder = order->second;
    }
    std::string outName = n.outputs[0];
    // MatMul + Add of a constant vector is a Gemm with a bias.
    if (const Node* add = soleConsumer(n.outputs[0]); add && add->op == "Add" && add->inputs.size() == 2) {
        const std::string& other = add->inputs[0] == n.outputs[0] ? add->inputs[1] : add->inputs[0];
        const TensorData* b = initializer(other);
        if (b && !b->isInteger && b->elements() == s.outFeatures) {
            s.bias = other;
            s.fused = add->name;
            fusedAway_.insert(add->name);
            outName = add->outputs[0];
        }
    }
    const std::string beforeRelu = outName;
    fuseRelu(outName, s, outName);
    VKFACE_ASSIGN(s.output, addValue(outName, {plan_.batch, s.outFeatures}, -1, 0));
    ids_[n.outputs[0]] = s.output;
    ids_[beforeRelu] = s.output;
    pushStep(std::move(s));
    lowered_.insert(n.name);
    return {};
}

} // namespace vkface::plan::detail
