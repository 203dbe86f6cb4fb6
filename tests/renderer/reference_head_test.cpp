// The reference head on the host: its 57 shapes in rig order, and that each does what its name says.
#include "renderer/reference_head.hpp"
#include "rig/rig.hpp"
#include "tests/renderer/renderer_fixture.hpp"

#include <gtest/gtest.h>

namespace vkface::renderer {
namespace {

using testing::referenceAvatar;

const MeshPart& part(const AvatarMesh& mesh, const std::string& name) {
    for (const MeshPart& p : mesh.parts) {
        if (p.name == name) {
            return p;
        }
    }
    ADD_FAILURE() << "no part " << name;
    return mesh.parts.front();
}

std::vector<std::uint32_t> partVertices(const AvatarMesh& mesh, const std::string& name) {
    const MeshPart& p = part(mesh, name);
    std::vector<std::uint32_t> v(mesh.indices.begin() + p.firstIndex,
                                 mesh.indices.begin() + p.firstIndex + p.indexCount);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

const MorphTarget& target(const AvatarMesh& mesh, const char* name) {
    return mesh.targets[*mesh.targetIndex(name)];
}

glm::vec3 deltaOf(const MorphTarget& t, std::uint32_t vertex) {
    for (const SparseDelta& d : t.positions) {
        if (d.vertex == vertex) {
            return d.delta;
        }
    }
    return glm::vec3(0.0f);
}

TEST(ReferenceHead, HasTheRigsShapesInRigOrder) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    ASSERT_EQ(mesh.targets.size(), rig::kShapeCount);
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        EXPECT_EQ(mesh.targets[i].name, rig::shapes()[i].name);
        EXPECT_FALSE(mesh.targets[i].positions.empty()) << mesh.targets[i].name << " moves nothing";
        // Sparse: a shape moves part of the head (the jaw's shapes about half of it).
        EXPECT_LT(mesh.targets[i].positions.size(), mesh.vertexCount() * 6 / 10) << mesh.targets[i].name;
    }
    EXPECT_LT(mesh.nonZeroDeltas(), mesh.vertexCount() * rig::kShapeCount / 4);
    EXPECT_TRUE(referenceAvatar().rig.report.missingRigShapes.empty());
    EXPECT_EQ(referenceAvatar().rig.report.drivenTargets, rig::kShapeCount);
    EXPECT_TRUE(validate(mesh).ok());
}

TEST(ReferenceHead, HasTheMouthsPartsAndEyes) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    for (const char* name : {"skin", "eyelids", "inner mouth", "upper teeth", "lower teeth", "upper gum", "lower gum",
                             "tongue", "left eye", "right eye", "left ear", "right ear"}) {
        EXPECT_GT(part(mesh, name).indexCount, 0u) << name;
    }
    const Landmarks& l = mesh.landmarks;
    EXPECT_GT(l.leftEye.x, 0.02f);
    EXPECT_LT(l.rightEye.x, -0.02f);
    EXPECT_LT(l.mouth.y, l.leftEye.y - 0.05f);
    EXPECT_GT(l.headHeight, 0.2f);
}

TEST(ReferenceHead, JawOpenRotatesTheLowerTeethAndLipDownAndBack) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    const MorphTarget& jaw = target(mesh, "jawOpen");
    float lowest = 0.0f;
    for (std::uint32_t v : partVertices(mesh, "lower teeth")) {
        const glm::vec3 d = deltaOf(jaw, v);
        lowest = std::min(lowest, d.y);
        EXPECT_LE(d.z, 1e-4f) << "a rotation about the hinge behind moves the front teeth back, not forward";
    }
    EXPECT_LT(lowest, -0.02f) << "jawOpen should drop the lower incisors by 2 cm or more";
    for (std::uint32_t v : partVertices(mesh, "upper teeth")) {
        EXPECT_EQ(deltaOf(jaw, v), glm::vec3(0.0f)) << "the upper teeth are fixed to the skull";
    }
}

TEST(ReferenceHead, BlinkClosesOneEyesLidsOnly) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    const MorphTarget& blink = target(mesh, "eyeBlinkLeft");
    float down = 0.0f;
    for (const SparseDelta& d : blink.positions) {
        EXPECT_GT(mesh.positions[d.vertex].x, 0.0f) << "the left blink moved a vertex on the right";
        down = std::min(down, d.delta.y);
    }
    EXPECT_LT(down, -0.005f) << "the upper lid's edge should travel over the eye";
}

TEST(ReferenceHead, TongueOutReachesPastTheLips) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    const MorphTarget& out = target(mesh, "tongueOut");
    float front = -1.0f, restFront = -1.0f;
    for (std::uint32_t v : partVertices(mesh, "tongue")) {
        front = std::max(front, mesh.positions[v].z + deltaOf(out, v).z);
        restFront = std::max(restFront, mesh.positions[v].z);
    }
    EXPECT_LT(restFront, mesh.landmarks.mouth.z - 0.01f) << "at rest the tongue is behind the teeth";
    EXPECT_GT(front, mesh.landmarks.mouth.z + 0.005f) << "tongueOut should bring the tip in front of the lips";
}

TEST(ReferenceHead, SidedShapesMoveTheirSide) {
    const AvatarMesh& mesh = referenceAvatar().mesh;
    for (const auto& [name, sign] :
         {std::pair{"mouthSmileLeft", 1.0f}, std::pair{"mouthSmileRight", -1.0f}, std::pair{"mouthFrownLeft", 1.0f},
          std::pair{"noseSneerRight", -1.0f}, std::pair{"eyeSquintRight", -1.0f}}) {
        double weighted = 0.0, total = 0.0;
        for (const SparseDelta& d : target(mesh, name).positions) {
            const double w = glm::length(d.delta);
            weighted += w * mesh.positions[d.vertex].x;
            total += w;
        }
        EXPECT_GT(sign * weighted / total, 0.01) << name;
    }
    // A smile lifts the mouth's corner; a pucker pushes the lips forward.
    float lift = 0.0f;
    for (const SparseDelta& d : target(mesh, "mouthSmileLeft").positions) {
        lift = std::max(lift, d.delta.y);
    }
    EXPECT_GT(lift, 0.005f);
    float forward = 0.0f;
    for (const SparseDelta& d : target(mesh, "mouthPucker").positions) {
        forward = std::max(forward, d.delta.z);
    }
    EXPECT_GT(forward, 0.007f);
}

TEST(ReferenceHead, AppearanceChangesTheFaceAndIsChecked) {
    Appearance wide;
    wide.faceWidth = 1.15f;
    wide.skinTone = 0.9f;
    wide.facialHair = 0.8f;
    auto head = buildReferenceHead(wide);
    ASSERT_TRUE(head) << head.error().message;
    const AvatarMesh& base = referenceAvatar().mesh;
    EXPECT_GT(bounds(head->positions).max.x, bounds(base.positions).max.x + 0.004f);
    float hair = 0.0f;
    for (const VertexMaterial& m : head->materials) {
        hair = std::max(hair, m.rest.w);
    }
    EXPECT_GT(hair, 0.5f) << "facial hair density should reach the chin";
    auto luminance = [](const glm::vec4& c) { return glm::dot(glm::vec3(c), glm::vec3(0.2126f, 0.7152f, 0.0722f)); };
    EXPECT_LT(luminance(head->materials[0].albedo), luminance(base.materials[0].albedo));

    Appearance bad;
    bad.skinTone = 1.5f;
    auto error = buildReferenceHead(bad);
    ASSERT_FALSE(error);
    EXPECT_NE(error.error().message.find("skinTone"), std::string::npos) << error.error().message;
    bad = Appearance{};
    bad.mouthWidth = 2.0f;
    error = buildReferenceHead(bad);
    ASSERT_FALSE(error);
    EXPECT_NE(error.error().message.find("mouthWidth"), std::string::npos) << error.error().message;
}

TEST(ReferenceHead, RandomAppearanceIsReproducible) {
    const Appearance a = Appearance::random(7), b = Appearance::random(7), c = Appearance::random(8);
    EXPECT_EQ(a.skinTone, b.skinTone);
    EXPECT_EQ(a.mouthWidth, b.mouthWidth);
    EXPECT_TRUE(a.skinTone != c.skinTone || a.mouthWidth != c.mouthWidth);
    EXPECT_TRUE(validate(a).ok());
    EXPECT_TRUE(validate(c).ok());
}

} // namespace
} // namespace vkface::renderer
