// Tensors: device buffers of float32 values with an NCHW shape ("NC" is NCHW with H = W = 1). Weights are
// not tensors: each op packs them into the precision it stores (Precision) at upload.
// Nothing moves between host and device unless upload() or download() is called.
#pragma once

#include "engine/memory.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkface {

// Weight storage precision; arithmetic is fp32 either way. Weights are packed into 32-bit words and unpacked
// in the kernel (unpackHalf2x16, integer shifts), so every precision runs on every device without 16- or
// 8-bit storage features, and a kernel loads four weights' worth of int8 per 32 bits (loads, not arithmetic,
// are what costs on a CPU driver). Int8 weights carry one scale per output feature. This is the one table
// that says what each precision is.
enum class Precision : std::uint32_t { Fp32, Fp16, Int8 };
struct PrecisionInfo {
    const char* name;             // "fp32", as on the command line
    std::uint32_t weightsPerWord; // weights packed in each 32-bit word
    std::uint32_t format;         // the kernels' WEIGHT_FORMAT specialization (kernels/config.h)
    double relTolerance;          // max error against a double-precision reference, relative to the magnitude
};
const PrecisionInfo& precisionInfo(Precision p);
Result<Precision> parsePrecision(std::string_view name);

struct Shape {
    std::uint32_t n = 1, c = 1, h = 1, w = 1;

    std::uint64_t perItem() const { return std::uint64_t(c) * h * w; }
    std::uint64_t elements() const { return perItem() * n; }
    bool operator==(const Shape&) const = default;
};
std::string toString(const Shape& s); // "1x3x58x65"

struct TensorDesc {
    Shape shape;

    std::uint64_t bytes() const { return shape.elements() * 4; }
};

// A window onto a buffer as a tensor of `shape`: item n, element i is buffer element offset + n*batchStride + i.
// A view with batchStride > shape.perItem() is one slice of a wider tensor, e.g. one input of a concatenation.
struct TensorView {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceSize bufferBytes = 0; // the whole VkBuffer (whole 16-byte texels for buffers vkface creates)
    std::uint32_t offset = 0;
    std::uint32_t batchStride = 0;
    Shape shape;

    // Features [begin, begin + count) of each item, seen as an N×count×1×1 tensor.
    TensorView features(std::uint32_t begin, std::uint32_t count) const;
    // The same elements as another shape with the same per-item count (Flatten, Reshape).
    TensorView reshaped(Shape s) const;
    // Items [first, first + count) of the batch.
    TensorView items(std::uint32_t first, std::uint32_t count) const;
    // Checks that every element the view addresses lies inside its buffer.
    bool fitsBuffer() const;
};

class Tensor {
public:
    static Result<Tensor> create(DeviceContext& device, const TensorDesc& desc, std::string_view name);

    Tensor() = default;
    Tensor(Tensor&&) noexcept = default;
    Tensor& operator=(Tensor&&) noexcept = default;

    const TensorDesc& desc() const { return desc_; }
    const Shape& shape() const { return desc_.shape; }
    const Buffer& buffer() const { return buffer_; }
    TensorView view() const;

    // Float32 tensors only; values.size() must equal the element count.
    Result<void> upload(std::span<const float> values);
    Result<std::vector<float>> download() const;
    // Fills every element with a quiet NaN, so that an element a kernel fails to write is caught by a test.
    Result<void> poison();

private:
    DeviceContext* device_ = nullptr;
    TensorDesc desc_;
    Buffer buffer_;
};

// Host-side fp16 conversion (round to nearest; overflow gives infinity), for weight uploads and references.
std::uint16_t toHalf(float v);
float fromHalf(std::uint16_t h);

} // namespace vkface
