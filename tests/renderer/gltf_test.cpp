// glTF avatars: the Khronos morph samples and the ICT-FaceKit head load with their vertex and target counts,
// retarget from the rig by name, render, and a malformed file is a clear error.
#include "renderer/gltf_avatar.hpp"
#include "rig/rig.hpp"
#include "tests/renderer/renderer_fixture.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace vkface::renderer {
namespace {

using testing::assetPath;

const char* const kIct = "ict-facekit/ict_facekit_arkit53_sparse.glb";

struct Sample {
    const char* path;
    std::size_t vertices;
    std::size_t targets;
    std::size_t parts;
    NormalMode normals;
};

const Sample kSamples[] = {
    {"gltf-morph/SimpleMorph/glTF/SimpleMorph.gltf", 3, 2, 1, NormalMode::Recompute},
    {"gltf-morph/SimpleMorph/glTF-Embedded/SimpleMorph.gltf", 3, 2, 1, NormalMode::Recompute},
    {"gltf-morph/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf", 24, 2, 1, NormalMode::Blend},
    {"gltf-morph/AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf", 1876, 2, 1, NormalMode::Blend},
    {"gltf-morph/MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf", 30, 1, 2, NormalMode::Recompute},
    {"gltf-morph/MorphStressTest/glTF/MorphStressTest.gltf", 1528, 8, 2, NormalMode::Blend},
    {kIct, 28911, 53, 12, NormalMode::Recompute},
};

class GltfSampleAsset : public vkface::testing::DeviceTest, public ::testing::WithParamInterface<Sample> {};

TEST_P(GltfSampleAsset, LoadsAndRendersWithItsCounts) {
    const Sample& s = GetParam();
    auto avatar = loadAvatar(assetPath(s.path));
    ASSERT_TRUE(avatar) << avatar.error().message;
    const AvatarMesh& mesh = avatar->mesh;
    EXPECT_EQ(mesh.vertexCount(), s.vertices);
    EXPECT_EQ(mesh.targets.size(), s.targets);
    EXPECT_EQ(mesh.parts.size(), s.parts);
    EXPECT_EQ(mesh.normalMode, s.normals);
    for (const MorphTarget& t : mesh.targets) {
        EXPECT_FALSE(t.positions.empty()) << t.name;
    }

    // Drive every target fully through its own weights and check the image shows the avatar and changes.
    auto gpu = GpuAvatar::create(device(), mesh, identityRetarget(static_cast<std::uint32_t>(s.targets)));
    ASSERT_TRUE(gpu) << gpu.error().message;
    auto renderer = OffscreenRenderer::create(device(), *gpu, 96, 72);
    ASSERT_TRUE(renderer) << renderer.error().message;
    // Tilted towards the camera, so that flat samples (MorphPrimitivesTest is a horizontal plane) face it.
    ViewSpec view;
    view.pose.rotation = glm::angleAxis(glm::radians(35.0f), glm::vec3(1.0f, 0.0f, 0.0f));
    const FrameSetup setup = frameSetup(view, mesh, 96, 72);
    renderer->setWeights(std::vector<float>(s.targets, 0.0f));
    auto rest = renderer->render(setup);
    ASSERT_TRUE(rest) << rest.error().message;
    renderer->setWeights(std::vector<float>(s.targets, 1.0f));
    auto morphed = renderer->render(setup);
    ASSERT_TRUE(morphed) << morphed.error().message;
    std::size_t covered = 0;
    for (std::size_t i = 0; i < rest->pixels.size(); i += 3) {
        covered += std::abs(int(rest->pixels[i]) - int(rest->pixels[0])) +
                       std::abs(int(rest->pixels[i + 1]) - int(rest->pixels[1])) >
                   10;
    }
    EXPECT_GT(covered, rest->pixels.size() / 3 / 100) << "the avatar should cover some of the image";
    EXPECT_GT(compareImages(*rest, *morphed, 8).fractionOver, 0.0) << "the targets should change the image";
}

INSTANTIATE_TEST_SUITE_P(Assets, GltfSampleAsset, ::testing::ValuesIn(kSamples),
                         [](const ::testing::TestParamInfo<Sample>& param) {
                             std::string name = std::filesystem::path(param.param.path).stem().string();
                             if (std::string(param.param.path).find("Embedded") != std::string::npos) {
                                 name += "Embedded";
                             }
                             std::erase_if(name, [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); });
                             return name;
                         });

TEST(GltfAvatar, ReadsNamesDefaultWeightsAndSparseDeltas) {
    auto stress = loadGltfAvatar(assetPath("gltf-morph/MorphStressTest/glTF/MorphStressTest.gltf"));
    ASSERT_TRUE(stress) << stress.error().message;
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(stress->targets[std::size_t(i)].name, "Key " + std::to_string(i + 1));
    }
    auto simple = loadGltfAvatar(assetPath("gltf-morph/SimpleMorph/glTF/SimpleMorph.gltf"));
    ASSERT_TRUE(simple) << simple.error().message;
    EXPECT_EQ(simple->defaultWeights, (std::vector<float>{0.5f, 0.5f}));

    // ICT's targets are sparse accessors: each moves a part of the head, with the values stored.
    auto ict = loadGltfAvatar(assetPath(kIct));
    ASSERT_TRUE(ict) << ict.error().message;
    const MorphTarget& jaw = ict->targets[*ict->targetIndex("jawOpen")];
    EXPECT_GT(jaw.positions.size(), 1000u);
    EXPECT_LT(jaw.positions.size(), ict->vertexCount());
    EXPECT_LT(ict->nonZeroDeltas(), ict->vertexCount() * ict->targets.size() / 2);
    float drop = 0.0f;
    for (const SparseDelta& d : jaw.positions) {
        drop = std::min(drop, d.delta.y);
    }
    EXPECT_LT(drop, -0.01f) << "ICT's jawOpen lowers the chin by centimetres";
}

TEST(GltfAvatar, IctRetargetsFromTheRigByName) {
    auto avatar = loadAvatar(assetPath(kIct));
    ASSERT_TRUE(avatar) << avatar.error().message;
    const RetargetMatrix& m = avatar->rig.matrix;
    auto drivers = [&](const char* targetName) {
        std::vector<std::string> out;
        const std::size_t t = *avatar->mesh.targetIndex(targetName);
        for (std::uint32_t k = m.rowStart[t]; k < m.rowStart[t + 1]; ++k) {
            out.emplace_back(rig::shapes()[m.column[k]].name);
        }
        return out;
    };
    using V = std::vector<std::string>;
    EXPECT_EQ(drivers("jawOpen"), V{"jawOpen"});
    EXPECT_EQ(drivers("mouthSmile_L"), V{"mouthSmileLeft"});
    EXPECT_EQ(drivers("eyeBlink_R"), V{"eyeBlinkRight"});
    // One rig weight drives both halves of a split pair.
    EXPECT_EQ(drivers("browInnerUp_L"), V{"browInnerUp"});
    EXPECT_EQ(drivers("browInnerUp_R"), V{"browInnerUp"});
    EXPECT_EQ(drivers("cheekPuff_L"), V{"cheekPuff"});
    EXPECT_EQ(drivers("cheekPuff_R"), V{"cheekPuff"});
    EXPECT_EQ(drivers("browOuterUp_R"), V{"browOuterUp"});
    EXPECT_TRUE(drivers("eyeLookUp_L").empty());

    const RetargetReport& report = avatar->rig.report;
    for (const char* missing : {"tongueOut", "visemeAA", "jawClench", "cheekSuck"}) {
        EXPECT_NE(std::find(report.missingRigShapes.begin(), report.missingRigShapes.end(), missing),
                  report.missingRigShapes.end())
            << missing;
    }
    EXPECT_EQ(std::find(report.missingRigShapes.begin(), report.missingRigShapes.end(), "jawOpen"),
              report.missingRigShapes.end());
    const std::string warning = report.missingWarning();
    EXPECT_NE(warning.find("tongueOut"), std::string::npos) << warning;
    EXPECT_EQ(warning.find("tongueOut"), warning.rfind("tongueOut")) << "each missing shape is listed once";
    // The mouth and eyes are found from what the shapes move.
    const Landmarks& l = avatar->mesh.landmarks;
    EXPECT_GT(l.leftEye.x, l.rightEye.x);
    EXPECT_LT(l.mouth.y, l.leftEye.y - 0.04f);
}

TEST(GltfAvatar, MappingFileNamesOtherSchemes) {
    const std::string json = R"({
        "targets": { "mesh 0/target 0": "JawOpen",
                     "mesh 0/target 1": { "mouthSmileLeft": 0.5, "mouthSmile_R": 0.5 } },
        "landmarks": { "mouth": [0.0, 0.2, 0.1] } })";
    auto mapping = parseNameMapping(json, "test mapping");
    ASSERT_TRUE(mapping) << mapping.error().message;
    auto mesh = loadGltfAvatar(assetPath("gltf-morph/SimpleMorph/glTF/SimpleMorph.gltf"));
    ASSERT_TRUE(mesh) << mesh.error().message;
    auto rig = retargetToRig(*mesh, &*mapping);
    ASSERT_TRUE(rig) << rig.error().message;
    std::vector<float> w(rig::kShapeCount, 0.0f);
    w[*rig::indexOf("jawOpen")] = 0.8f;
    w[*rig::indexOf("mouthSmileLeft")] = 1.0f;
    w[*rig::indexOf("mouthSmileRight")] = 0.5f;
    EXPECT_EQ(rig->matrix.apply(w), (std::vector<float>{0.8f, 0.75f}));
    EXPECT_EQ(mapping->mouth, glm::vec3(0.0f, 0.2f, 0.1f));

    auto unknownTarget = parseNameMapping(R"({"targets": {"nose": "jawOpen"}})", "m");
    ASSERT_TRUE(unknownTarget);
    auto bad = retargetToRig(*mesh, &*unknownTarget);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("'nose'"), std::string::npos) << bad.error().message;
    auto unknownShape = parseNameMapping(R"({"targets": {"mesh 0/target 0": "wiggleEars"}})", "m");
    ASSERT_FALSE(unknownShape);
    EXPECT_NE(unknownShape.error().message.find("'wiggleEars' is not a rig shape"), std::string::npos)
        << unknownShape.error().message;
    auto broken = parseNameMapping("{ \"targets\": ", "broken.json");
    ASSERT_FALSE(broken);
    EXPECT_NE(broken.error().message.find("broken.json is not valid JSON"), std::string::npos)
        << broken.error().message;
}

// Malformed files, written next to a 36-byte buffer holding one triangle.
class MalformedGltf : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ =
            std::filesystem::temp_directory_path() / ("vkface-gltf-" + std::to_string(::getpid()) + "-" +
                                                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
        std::filesystem::create_directories(dir_);
        const float triangle[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        std::ofstream(dir_ / "tri.bin", std::ios::binary).write(reinterpret_cast<const char*>(triangle), 36);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }

    std::string write(const std::string& json) {
        const std::filesystem::path p = dir_ / "avatar.gltf";
        std::ofstream(p) << json;
        return p.string();
    }
    static std::string withAccessor(const std::string& accessor,
                                    const std::string& primitive = R"({"attributes": {"POSITION": 0}})") {
        return R"({"asset": {"version": "2.0"}, "buffers": [{"uri": "tri.bin", "byteLength": 36}],
                   "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [)" +
               accessor + R"(], "meshes": [{"primitives": [)" + primitive +
               R"(]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";
    }

    std::filesystem::path dir_;
};

TEST_F(MalformedGltf, AValidTriangleLoads) {
    auto mesh = loadGltfAvatar(write(withAccessor(
        R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]})")));
    ASSERT_TRUE(mesh) << mesh.error().message;
    EXPECT_EQ(mesh->vertexCount(), 3u);
    EXPECT_EQ(mesh->triangleCount(), 1u);
}

TEST_F(MalformedGltf, NotJsonIsAnError) {
    auto mesh = loadGltfAvatar(write("{ this is not json"));
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("is not a glTF 2.0 file"), std::string::npos) << mesh.error().message;
}

TEST_F(MalformedGltf, AnAccessorPastItsBufferIsAnError) {
    auto mesh = loadGltfAvatar(write(withAccessor(
        R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]})")));
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("avatar.gltf"), std::string::npos) << mesh.error().message;
}

TEST_F(MalformedGltf, PositionsThatAreNotVec3FloatAreAnError) {
    auto mesh = loadGltfAvatar(
        write(withAccessor(R"({"bufferView": 0, "componentType": 5126, "count": 9, "type": "SCALAR"})")));
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("must be VEC3 of FLOAT"), std::string::npos) << mesh.error().message;
}

TEST_F(MalformedGltf, AMissingPositionIsAnError) {
    auto mesh = loadGltfAvatar(write(withAccessor(
        R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]})",
        R"({"attributes": {"NORMAL": 0}})")));
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("POSITION"), std::string::npos) << mesh.error().message;
}

TEST_F(MalformedGltf, AMissingFileIsAnError) {
    auto mesh = loadGltfAvatar(dir_ / "nowhere.glb");
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("does not exist"), std::string::npos) << mesh.error().message;
}

TEST_F(MalformedGltf, AHugeAccessorCountIsAnErrorNotAnAllocation) {
    for (const char* accessor : {R"({"bufferView": 0, "componentType": 5126, "count": 3000000000, "type": "VEC3"})",
                                 R"({"componentType": 5126, "count": 3000000000, "type": "VEC3",
              "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5125},
                         "values": {"bufferView": 0}}})"}) {
        auto mesh = loadGltfAvatar(write(withAccessor(accessor)));
        ASSERT_FALSE(mesh) << accessor;
        EXPECT_NE(mesh.error().message.find("claims 3000000000 elements"), std::string::npos) << mesh.error().message;
        EXPECT_NE(mesh.error().message.find("avatar.gltf"), std::string::npos) << mesh.error().message;
    }
}

TEST_F(MalformedGltf, AHugeStrideDoesNotWrapAround) {
    const std::string json = R"({"asset": {"version": "2.0"}, "buffers": [{"uri": "tri.bin", "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36, "byteStride": 9223372036854775807}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}], "scene": 0})";
    auto mesh = loadGltfAvatar(write(json));
    ASSERT_FALSE(mesh);
}

TEST_F(MalformedGltf, BufferUrisOutsideTheModelsFolderAreRefused) {
    // A secret beside the model's folder, and the model's own buffer one folder up or at an absolute path.
    const std::filesystem::path model = dir_ / "model";
    std::filesystem::create_directories(model);
    std::filesystem::copy_file(dir_ / "tri.bin", dir_ / "secret.bin");
    for (const std::string& uri : {std::string("../secret.bin"), (dir_ / "secret.bin").string(),
                                   std::string("../../../../../../../../etc/passwd")}) {
        std::string json = withAccessor(
            R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]})");
        json.replace(json.find("tri.bin"), 7, uri);
        const std::filesystem::path p = model / "avatar.gltf";
        std::ofstream(p) << json;
        auto mesh = loadGltfAvatar(p);
        ASSERT_FALSE(mesh) << uri;
        // tinygltf joins an absolute URI to the model's folder, where no such file is found.
        const std::string& message = mesh.error().message;
        EXPECT_TRUE(message.find("outside the model's folder") != std::string::npos ||
                    (uri[0] == '/' && message.find("not found") != std::string::npos))
            << message;
    }
    // Beside it, and below it, are fine.
    std::filesystem::create_directories(model / "buffers");
    std::filesystem::copy_file(dir_ / "tri.bin", model / "buffers" / "tri.bin");
    std::string json = withAccessor(
        R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]})");
    json.replace(json.find("tri.bin"), 7, "buffers/tri.bin");
    std::ofstream(model / "avatar.gltf") << json;
    auto mesh = loadGltfAvatar(model / "avatar.gltf");
    ASSERT_TRUE(mesh) << mesh.error().message;
    EXPECT_EQ(mesh->vertexCount(), 3u);
}

TEST(NameMappingFile, OutOfRangeNumbersAreErrorsNotExceptions) {
    for (const char* text :
         {R"({"targets": {"smile": {"mouthSmileLeft": 1e400}}})", R"({"targets": {"smile": {"mouthSmileLeft": 1e30}}})",
          R"({"landmarks": {"mouth": [0, 1e300, 0]}})"}) {
        auto mapping = parseNameMapping(text, "map.json");
        ASSERT_FALSE(mapping) << text;
        EXPECT_NE(mapping.error().message.find("map.json"), std::string::npos) << mapping.error().message;
    }
}

} // namespace
} // namespace vkface::renderer
