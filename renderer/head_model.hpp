// The parametric model behind the reference head (reference_head.hpp): a fixed topology and a function from
// muscle-level controls to vertex positions. Shapes are evaluate(controls) − evaluate({}); nothing else
// about a shape is stored, so every appearance gets its own consistent shapes.
//
// Parts and how they are built:
//   skin    a face patch, a grid over (x, y) whose z is the face's relief, cut along two slits per eye and
//           one for the mouth (upper and lower lid, upper and lower lip), ringed by the rest of the head and
//           a neck, closed at the back
//   bag     the inside of the mouth, a pouch hanging from the lips' slit back to the throat
//   teeth   two arches of rounded crowns, with gum ridges
//   tongue  a tube around a centre line from tip to root
//   eyes    two eyeballs with cornea, iris and pupil, each in a socket that fills the gap under the lids
//   ears    two cupped shells on the sides of the skull
// Units are metres, Y up, facing +Z, +X the head's left.
#pragma once

#include "renderer/avatar_mesh.hpp"
#include "renderer/reference_head.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace vkface::renderer::head {

// Skin is the face patch (evaluated from its grid position), SkinRing the rest of the head (from its rest
// position).
enum class Part : std::uint8_t {
    Skin,
    SkinRing,
    MouthBag,
    UpperTeeth,
    LowerTeeth,
    UpperGum,
    LowerGum,
    Tongue,
    Eye,
    EyeSocket,
    Ear
};

// Muscle-level controls; 0 is neutral, 1 the full action. [0] is the head's left side, [1] its right.
struct Controls {
    float jawOpen = 0, jawForward = 0, jawSide = 0 /* +left */, jawClench = 0;
    std::array<float, 2> cornerUp{}, cornerDown{}, cornerOut{}, cornerBack{};
    std::array<float, 2> upperLipUp{}, lowerLipDown{}, lipPress{}, lipTighten{};
    float pucker = 0, funnel = 0, rollUpper = 0, rollLower = 0, shrugUpper = 0, shrugLower = 0;
    float mouthShift = 0 /* +left */, lowerLipBite = 0, upperLipBite = 0, lipsClose = 0;
    float cheekPuff = 0, cheekSuck = 0;
    std::array<float, 2> cheekRaise{}, noseSneer{};
    float tongueOut = 0, tongueUp = 0, tongueDown = 0, tongueCurl = 0, tongueBack = 0;
    std::array<float, 2> upperLidClose{}, lowerLidRaise{};
    std::array<float, 2> browInnerUp{}, browOuterUp{}, browDown{};
};

// Dimensions of one face, from its Appearance.
struct Dimensions {
    glm::vec3 centre; // of the skull ellipsoid
    float skullX, skullUp, skullDown, skullFront, skullBack;
    float jawTaper;             // how much narrower the jaw is than the skull
    float eyeX, eyeZ;           // eyeball centres at (±eyeX, 0, eyeZ)
    float eyeRadius, lidRadius; // eyeball; the lids' sphere around it
    float eyeInner, eyeOuter;   // |x| of the eye corners
    float lidUp, lidDown;       // opening of the upper and lower lid at rest
    float mouthY, mouthHalfWidth;
    float upperLipHeight, lowerLipHeight, lipFullness;
    float noseTipY, noseWidth, noseLength;
    float chinY, bottomY, topY; // the face patch spans bottomY … topY
    glm::vec2 jawHinge;         // (y, z) of the jaw's rotation axis, parallel to X
};

Dimensions dimensionsFor(const Appearance& a);

struct VertexInfo {
    Part part = Part::Skin;
    std::int8_t side = 0; // on a slit: +1 the upper copy, −1 the lower copy; 0 elsewhere (and at corners)
    std::int8_t eye = 0;  // eye slits and eyeballs: +1 the left eye, −1 the right
    // skin: rest (x, y) and 0; bag: slit column, depth v in [0, 1], 1 for a side wall's hub; tongue: (u, φ,
    // 0); rigid parts and SkinRing: the rest position
    glm::vec3 param{0.0f};
};

class HeadModel {
public:
    explicit HeadModel(const Appearance& appearance);

    const Dimensions& dimensions() const { return dims_; }
    const std::vector<VertexInfo>& vertices() const { return vertices_; }
    const std::vector<std::uint32_t>& indices() const { return indices_; }
    const std::vector<MeshPart>& parts() const { return parts_; }
    std::vector<glm::vec3> evaluate(const Controls& controls) const;
    Landmarks landmarks() const;

    // The face's surface z at (x, y) with the lids and slits as they rest (for materials and tests).
    float surfaceZ(float x, float y) const;
    // The surface z of the face patch at (x, y), with the lip relief of the upper (1) or lower (0) lip.
    float faceZ(float x, float y, float upper) const;
    // Which side of the mouth (x, y) is on: 1 above the slit, 0 below, blended beyond the corners. `side` is
    // the slit copy's side where the vertex is one.
    float upperness(float x, float y, int side) const;

private:
    // Building (head_model.cpp).
    void buildSkin();
    void buildBag();
    void buildTeeth();
    void buildTongue();
    void buildEyes();
    void buildEars();
    std::uint32_t addVertex(Part part, glm::vec3 param, std::int8_t side = 0, std::int8_t eye = 0);
    void addTriangle(std::uint32_t a, std::uint32_t b, std::uint32_t c);
    void beginPart(const char* name);
    void endPart();
    // Closed surfaces (a tooth, the tongue, an eyeball) are made to face outward once everything is built.
    void addShell(std::size_t firstIndex);
    // Triangles of a closed tube: `rings` rings of `around` vertices from `first`, capped by two poles.
    void addClosedTube(std::uint32_t first, int rings, int around, std::uint32_t startPole, std::uint32_t endPole);
    void orientShells();

    // The surface (head_model.cpp, head_face.cpp).
    bool insideHead(const glm::vec3& p) const;
    float baseZ(float x, float y) const;
    float patchHalfWidth(float y) const;
    float eyelidShift(float x, float y, int side, const Controls& c) const;

    // Evaluation (head_deform.cpp).
    glm::vec3 skinPosition(std::size_t index, const Controls& c) const;
    glm::vec3 lipDisplacement(float x, float d, float upperness, const Controls& c) const;
    glm::vec3 faceDisplacement(const glm::vec3& p, float x, float y, const Controls& c) const;
    float jawWeight(const glm::vec3& rest, float upper) const;
    glm::vec3 jawTransform(const glm::vec3& p, float weight, const Controls& c) const;
    glm::vec3 tonguePosition(const VertexInfo& v, const Controls& c) const;
    glm::vec3 bagRest(const VertexInfo& v) const;
    glm::vec3 bagPosition(std::size_t index, const Controls& c) const;
    // What evaluate() needs of the rest pose, computed once.
    void cacheRest();

    Dimensions dims_;
    std::vector<VertexInfo> vertices_;
    std::vector<std::uint32_t> indices_;
    std::vector<MeshPart> parts_;

    // Skin grid: row y values, per-row half-widths and column fractions; the slit rows and their corners.
    std::vector<float> rowY_;
    std::vector<float> rowHalfWidth_;
    std::vector<float> columnFraction_;
    int mouthRow_ = 0, mouthLeft_ = 0, mouthRight_ = 0; // corner columns (left is +x)
    int eyeRow_ = 0;
    std::array<int, 2> eyeInnerColumn_{}, eyeOuterColumn_{}; // [0] left eye, [1] right eye
    // The mouth slit's vertices per column from mouthRight_ to mouthLeft_: upper and lower copy (equal at
    // the corners).
    std::vector<std::uint32_t> slitUpper_, slitLower_;
    int bagRows_ = 0;
    std::vector<std::pair<std::size_t, std::size_t>> shells_; // [first, end) of indices_
    // Per vertex: skin, (y of the lids at rest, z at rest, 0); bag, its rest position.
    std::vector<glm::vec3> cache_;
    float slitZ_ = 0.0f; // z of the middle of the lips' slit at rest
};

} // namespace vkface::renderer::head
