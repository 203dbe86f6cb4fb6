// blendshape_names, the ONNX metadata key that face-tracking tools (Baballonia) read for a model's output names:
// written beside vkface's own keys, and read back into them (engine/onnx.hpp).
#include "engine/onnx.hpp"
#include "face/networks.hpp"
#include "rig/rig.hpp"

#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>

namespace vkface {
namespace {

onnx::ModelProto exported(const graph::Graph& g) {
    Result<std::vector<std::byte>> bytes = exportOnnx(g);
    EXPECT_TRUE(bytes) << bytes.error().message;
    onnx::ModelProto model;
    EXPECT_TRUE(bytes && model.ParseFromArray(bytes->data(), static_cast<int>(bytes->size())));
    return model;
}

Result<graph::Graph> imported(const onnx::ModelProto& model) {
    std::string bytes = model.SerializeAsString();
    return importOnnx(std::as_bytes(std::span(bytes.data(), bytes.size())));
}

std::string metadata(const onnx::ModelProto& model, const std::string& key) {
    for (const onnx::StringStringEntryProto& e : model.metadata_props()) {
        if (e.key() == key) {
            return e.value();
        }
    }
    return "(absent)";
}

void setMetadata(onnx::ModelProto& model, const std::string& key, const std::string* value) {
    auto* props = model.mutable_metadata_props();
    for (int i = 0; i < props->size(); ++i) {
        if (props->Get(i).key() == key) {
            if (value) {
                props->Mutable(i)->set_value(*value);
            } else {
                props->DeleteSubrange(i, 1);
            }
            return;
        }
    }
}

graph::Graph mouthNetwork() {
    Result<graph::Graph> g = face::buildNetwork(face::NetworkKind::MouthExpression, face::smallConfig(), 3);
    EXPECT_TRUE(g) << g.error().message;
    return std::move(g).value();
}

TEST(OnnxBlendshapeNames, ExportWritesTheOutputNamesAsAJsonArray) {
    const graph::Graph g = mouthNetwork();
    const onnx::ModelProto model = exported(g);
    std::string expected = "[";
    for (const rig::Blendshape& s : rig::lowerFace()) {
        expected += (expected.size() > 1 ? ",\"" : "\"") + std::string(s.name) + "\"";
    }
    expected += "]";
    EXPECT_EQ(metadata(model, kOnnxBlendshapeNames), expected);
    EXPECT_EQ(metadata(model, graph::kMetaOutputNames), g.metadata.at(graph::kMetaOutputNames));
    // Read back, it is vkface's own key again: the graph round-trips.
    Result<graph::Graph> back = imported(model);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->metadata, g.metadata);
}

TEST(OnnxBlendshapeNames, AModelWithOnlyBlendshapeNamesGetsItsOutputNames) {
    const graph::Graph g = mouthNetwork();
    onnx::ModelProto model = exported(g);
    setMetadata(model, graph::kMetaOutputNames, nullptr);
    Result<graph::Graph> back = imported(model);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->metadata.at(graph::kMetaOutputNames), g.metadata.at(graph::kMetaOutputNames));
    EXPECT_EQ(back->metadata.count(kOnnxBlendshapeNames), 0u);
}

TEST(OnnxBlendshapeNames, DisagreeingOrMalformedNamesAreRefused) {
    onnx::ModelProto model = exported(mouthNetwork());
    const std::string other = R"(["jawOpen","mouthClose"])";
    setMetadata(model, kOnnxBlendshapeNames, &other);
    Result<graph::Graph> disagreeing = imported(model);
    ASSERT_FALSE(disagreeing);
    EXPECT_NE(disagreeing.error().message.find("name different outputs"), std::string::npos)
        << disagreeing.error().message;
    for (std::string bad : {R"({"jawOpen": 1})", R"(["jawOpen", 3])", "[\"jaw,Open\"]", "not json"}) {
        setMetadata(model, kOnnxBlendshapeNames, &bad);
        Result<graph::Graph> refused = imported(model);
        ASSERT_FALSE(refused) << bad;
        EXPECT_NE(refused.error().message.find("blendshape_names"), std::string::npos) << refused.error().message;
    }
}

} // namespace
} // namespace vkface
