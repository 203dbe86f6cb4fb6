#include "engine/tensor.hpp"

#include "kernels/config.h"

#include <fmt/format.h>
#include <glm/gtc/packing.hpp>
#include <limits>

namespace vkface {

namespace {
// Tolerances: fp32 rounding; fp16 rounds each weight to 11 bits (relative error 2^-11); int8 to half a step of
// 1/127 of the largest weight of its output, which bounds the error by about 1/254 of the magnitude when
// the weights of an output are of similar size.
const PrecisionInfo kPrecisions[] = {
    /* Fp32 */ {"fp32", 1, VKFACE_WEIGHTS_FP32, 1e-5},
    /* Fp16 */ {"fp16", 2, VKFACE_WEIGHTS_FP16, 3e-3},
    /* Int8 */ {"int8", 4, VKFACE_WEIGHTS_INT8, 1e-2},
};
} // namespace

const PrecisionInfo& precisionInfo(Precision p) {
    return kPrecisions[static_cast<std::uint32_t>(p)];
}

Result<Precision> parsePrecision(std::string_view name) {
    if (name == "fp32") {
        return Precision::Fp32;
    }
    if (name == "fp16") {
        return Precision::Fp16;
    }
    if (name == "int8") {
        return Precision::Int8;
    }
    return makeError(fmt::format("unknown precision '{}'; use fp32, fp16 or int8", name));
}

std::string toString(const Shape& s) {
    return fmt::format("{}x{}x{}x{}", s.n, s.c, s.h, s.w);
}

TensorView TensorView::features(std::uint32_t begin, std::uint32_t count) const {
    VKFACE_CHECK(std::uint64_t(begin) + count <= shape.perItem());
    TensorView v = *this;
    v.offset = offset + begin;
    v.shape = Shape{shape.n, count, 1, 1};
    return v;
}

TensorView TensorView::items(std::uint32_t first, std::uint32_t count) const {
    VKFACE_CHECK(count > 0 && std::uint64_t(first) + count <= shape.n);
    TensorView v = *this;
    v.offset = offset + first * batchStride;
    v.shape.n = count;
    return v;
}

TensorView TensorView::reshaped(Shape s) const {
    VKFACE_CHECK(s.n == shape.n && s.perItem() == shape.perItem());
    TensorView v = *this;
    v.shape = s;
    return v;
}

bool TensorView::fitsBuffer() const {
    if (shape.elements() == 0) {
        return true;
    }
    const std::uint64_t last = std::uint64_t(offset) + std::uint64_t(shape.n - 1) * batchStride + shape.perItem();
    return last * 4 <= bufferBytes && (shape.n == 1 || batchStride >= shape.perItem());
}

Result<Tensor> Tensor::create(DeviceContext& device, const TensorDesc& desc, std::string_view name) {
    if (desc.shape.elements() == 0) {
        return makeError(fmt::format("tensor '{}' has an empty shape {}", name, toString(desc.shape)));
    }
    if (desc.shape.elements() > std::numeric_limits<std::uint32_t>::max()) {
        return makeError(
            fmt::format("tensor '{}' of shape {} has more than 2^32 elements", name, toString(desc.shape)));
    }
    if (desc.bytes() > device.limits().maxStorageBufferRange) {
        return makeError(fmt::format("tensor '{}' of shape {} needs {:.1f} MiB, more than one storage-buffer binding "
                                     "may address on this device ({:.1f} MiB); use a smaller batch",
                                     name, toString(desc.shape), desc.bytes() / 1048576.0,
                                     device.limits().maxStorageBufferRange / 1048576.0),
                         VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Tensor t;
    t.device_ = &device;
    t.desc_ = desc;
    VKFACE_ASSIGN(t.buffer_, Buffer::create(device, desc.bytes(), kStorageUsage, MemoryUse::Device, name));
    return t;
}

TensorView Tensor::view() const {
    TensorView v;
    v.buffer = buffer_.handle();
    v.bufferBytes = buffer_.allocatedSize();
    v.offset = 0;
    v.batchStride = static_cast<std::uint32_t>(desc_.shape.perItem());
    v.shape = desc_.shape;
    return v;
}

Result<void> Tensor::upload(std::span<const float> values) {
    VKFACE_CHECK(values.size() == desc_.shape.elements());
    return uploadBytes(*device_, buffer_, 0, std::as_bytes(values));
}

Result<std::vector<float>> Tensor::download() const {
    std::vector<float> out(desc_.shape.elements());
    VKFACE_TRY(downloadBytes(*device_, buffer_, 0, std::as_writable_bytes(std::span(out))));
    return out;
}

Result<void> Tensor::poison() {
    constexpr std::uint32_t kQuietNaN = 0x7fc00000u;
    const VkDeviceSize bytes = (buffer_.size() / 4) * 4;
    return fillWords(*device_, buffer_, 0, bytes, kQuietNaN);
}

std::uint16_t toHalf(float v) {
    return glm::packHalf1x16(v);
}
float fromHalf(std::uint16_t h) {
    return glm::unpackHalf1x16(h);
}

} // namespace vkface
