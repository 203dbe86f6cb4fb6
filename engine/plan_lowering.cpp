#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::plan::detail {

namespace {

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

} // namespace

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

Result<void> Builder::lower(const Node& n) {
    const OpKind* kind = opKindForOnnx(n.op);
    if (!kind) {
        return makeError(fmt::format("node '{}': the op '{}' is not supported by vkface (supported: {})", n.name, n.op,
                                     supportedOnnxOps()));
    }
    return kind->lower(*this, n);
}

} // namespace vkface::plan::detail
