// Shared by the ONNX tests: models as protobuf messages, to edit into the cases a file can hold, and the
// temporary folders of tests/support.
#pragma once

#include "engine/onnx.hpp"
#include "tests/support/temp_dir.hpp"

#include <onnx/onnx_pb.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace vkface::testing {

inline onnx::ModelProto toProto(const graph::Graph& g) {
    auto bytes = exportOnnx(g);
    VKFACE_CHECK_MSG(bytes.ok(), bytes.ok() ? "" : bytes.error().message.c_str());
    onnx::ModelProto m;
    VKFACE_CHECK(m.ParseFromArray(bytes->data(), static_cast<int>(bytes->size())));
    return m;
}

inline std::vector<std::byte> toBytes(const onnx::ModelProto& m) {
    std::vector<std::byte> out(m.ByteSizeLong());
    VKFACE_CHECK(m.SerializeToArray(out.data(), static_cast<int>(out.size())));
    return out;
}

inline onnx::TensorProto& initializerOf(onnx::ModelProto& m, const std::string& name) {
    for (onnx::TensorProto& t : *m.mutable_graph()->mutable_initializer()) {
        if (t.name() == name) {
            return t;
        }
    }
    VKFACE_CHECK_MSG(false, "no such initializer");
    __builtin_unreachable();
}

inline onnx::NodeProto& nodeOf(onnx::ModelProto& m, const std::string& name) {
    for (onnx::NodeProto& n : *m.mutable_graph()->mutable_node()) {
        if (n.name() == name) {
            return n;
        }
    }
    VKFACE_CHECK_MSG(false, "no such node");
    __builtin_unreachable();
}

inline std::vector<std::byte> readBytes(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    std::vector<char> chars((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<std::byte> out(chars.size());
    std::transform(chars.begin(), chars.end(), out.begin(), [](char c) { return std::byte(c); });
    return out;
}

} // namespace vkface::testing
