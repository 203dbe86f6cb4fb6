#include "engine/spirv_interface.hpp"

#include <fmt/format.h>
#include <optional>

namespace vkface {

namespace {

// The few SPIR-V opcodes, decorations and storage classes the reflection reads (SPIR-V 1.5 specification,
// section 3).
constexpr std::uint32_t kOpTypeBool = 20, kOpTypeInt = 21, kOpTypeFloat = 22, kOpTypeImage = 25,
                        kOpTypeSampledImage = 27, kOpTypeStruct = 30, kOpTypePointer = 32, kOpSpecConstantTrue = 48,
                        kOpSpecConstantFalse = 49, kOpSpecConstant = 50, kOpVariable = 59, kOpDecorate = 71;
constexpr std::uint32_t kDecorationSpecId = 1, kDecorationBinding = 33, kDecorationDescriptorSet = 34;
constexpr std::uint32_t kStorageUniformConstant = 0, kStorageUniform = 2, kStorageStorageBuffer = 12;
constexpr std::uint32_t kDimBuffer = 5;

struct Type {
    std::uint32_t op = 0;
    std::uint32_t a = 0, b = 0, c = 0; // the operands the reflection needs, by opcode
};

} // namespace

std::string_view bindingKindName(BindingKind kind) {
    return kind == BindingKind::StorageBuffer ? "a storage buffer" : "a uniform texel buffer";
}

std::string_view specTypeName(kernels::SpecType type) {
    switch (type) {
    case kernels::SpecType::Bool:
        return "bool";
    case kernels::SpecType::Uint:
        return "uint";
    case kernels::SpecType::Int:
        return "int";
    case kernels::SpecType::Float:
        return "float";
    }
    return "?";
}

Result<ShaderInterface> reflectShader(std::span<const std::uint32_t> spirv, std::string_view what) {
    constexpr std::uint32_t kHeaderWords = 5;
    if (spirv.size() < kHeaderWords || spirv[0] != 0x07230203u) {
        return makeError(fmt::format("{} is not SPIR-V", what));
    }
    std::map<std::uint32_t, Type> types;                            // by result id
    std::map<std::uint32_t, std::uint32_t> specIds, sets, bindings; // decorations, by target id
    std::map<std::uint32_t, std::uint32_t> constantTypes;           // spec constant id -> type id
    std::map<std::uint32_t, std::uint32_t> variables;               // variable id -> pointer type id
    for (std::size_t at = kHeaderWords; at < spirv.size();) {
        const std::uint32_t words = spirv[at] >> 16, op = spirv[at] & 0xffffu;
        if (words == 0 || at + words > spirv.size()) {
            return makeError(fmt::format("{}: an instruction at word {} runs past the end", what, at));
        }
        const std::span<const std::uint32_t> w = spirv.subspan(at, words);
        auto operand = [&](std::size_t i) { return i < w.size() ? w[i] : 0u; };
        switch (op) {
        case kOpTypeBool:
        case kOpTypeInt:
        case kOpTypeFloat:
        case kOpTypeSampledImage:
        case kOpTypeStruct:
            types[operand(1)] = {op, operand(2), operand(3), 0};
            break;
        case kOpTypeImage: // result, sampled type, dim, depth, arrayed, ms, sampled
            types[operand(1)] = {op, operand(3), operand(7), 0};
            break;
        case kOpTypePointer: // result, storage class, type
            types[operand(1)] = {op, operand(2), operand(3), 0};
            break;
        case kOpSpecConstantTrue:
        case kOpSpecConstantFalse:
        case kOpSpecConstant:
            constantTypes[operand(2)] = operand(1);
            break;
        case kOpVariable:
            variables[operand(2)] = operand(1);
            break;
        case kOpDecorate:
            if (operand(2) == kDecorationSpecId) {
                specIds[operand(1)] = operand(3);
            } else if (operand(2) == kDecorationBinding) {
                bindings[operand(1)] = operand(3);
            } else if (operand(2) == kDecorationDescriptorSet) {
                sets[operand(1)] = operand(3);
            }
            break;
        default:
            break;
        }
        at += words;
    }

    ShaderInterface out;
    for (const auto& [target, specId] : specIds) {
        auto c = constantTypes.find(target);
        if (c == constantTypes.end()) {
            continue; // a SpecId on something else: the workgroup size's own components carry it too
        }
        const Type& t = types[c->second];
        std::optional<kernels::SpecType> type;
        if (t.op == kOpTypeBool) {
            type = kernels::SpecType::Bool;
        } else if (t.op == kOpTypeInt && t.a == 32) {
            type = t.b ? kernels::SpecType::Int : kernels::SpecType::Uint;
        } else if (t.op == kOpTypeFloat && t.a == 32) {
            type = kernels::SpecType::Float;
        }
        if (!type) {
            return makeError(
                fmt::format("{}: specialization constant {} is not a 32-bit scalar or a bool", what, specId));
        }
        auto [it, fresh] = out.constants.emplace(specId, *type);
        if (!fresh && it->second != *type) {
            return makeError(fmt::format("{}: specialization constant {} is declared with two types", what, specId));
        }
    }
    for (const auto& [target, binding] : bindings) {
        auto v = variables.find(target);
        if (v == variables.end()) {
            continue;
        }
        const std::uint32_t set = sets.count(target) ? sets[target] : 0;
        if (set != 0) {
            return makeError(fmt::format("{}: binding {} is in descriptor set {}; vkface kernels use set 0 only", what,
                                         binding, set));
        }
        const Type& pointer = types[v->second];
        std::optional<BindingKind> kind;
        if (pointer.op == kOpTypePointer && pointer.a == kStorageStorageBuffer) {
            kind = BindingKind::StorageBuffer;
        } else if (pointer.op == kOpTypePointer && pointer.a == kStorageUniformConstant) {
            Type image = types[pointer.b];
            if (image.op == kOpTypeSampledImage) {
                image = types[image.a];
            }
            if (image.op == kOpTypeImage && image.a == kDimBuffer && image.b == 1) {
                kind = BindingKind::UniformTexelBuffer;
            }
        } else if (pointer.op == kOpTypePointer && pointer.a == kStorageUniform) {
            return makeError(fmt::format("{}: binding {} is a uniform buffer; vkface binds storage buffers and "
                                         "uniform texel buffers",
                                         what, binding));
        }
        if (!kind) {
            return makeError(
                fmt::format("{}: binding {} is neither a storage buffer nor a uniform texel buffer", what, binding));
        }
        out.bindings[binding] = *kind;
    }
    return out;
}

} // namespace vkface
