#include "renderer/head_model.hpp"

#include "renderer/head_math.hpp"

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace vkface::renderer::head {

namespace {

constexpr int kColumns = 77; // across the face patch; odd, so one column runs down the middle
constexpr int kRings = 18;   // from the face patch's edge to the back of the head
constexpr int kBagRows = 14; // from the upper lip round the inside of the mouth to the lower lip
// The neck: an elliptic cylinder with rounded ends, from inside the head down to y = −0.24.
constexpr float kNeckX = 0.052f, kNeckZ = -0.018f, kNeckDepth = 0.054f, kNeckMidY = -0.10f, kNeckHalfHeight = 0.14f;

// Points at the quantiles of a density over [a, b]: `count` intervals, denser where `density` is larger.
std::vector<float> placeByDensity(float a, float b, int count, const std::function<float(float)>& density) {
    constexpr int kSamples = 512;
    std::vector<float> cumulative(kSamples + 1, 0.0f);
    for (int k = 0; k < kSamples; ++k) {
        const float y = a + (b - a) * (float(k) + 0.5f) / kSamples;
        cumulative[k + 1] = cumulative[k] + density(y);
    }
    std::vector<float> out;
    for (int i = 0; i <= count; ++i) {
        const float target = cumulative.back() * float(i) / float(count);
        int k = 0;
        while (k < kSamples - 1 && cumulative[k + 1] < target) {
            ++k;
        }
        const float span = cumulative[k + 1] - cumulative[k];
        const float f = span > 0 ? (target - cumulative[k]) / span : 0.0f;
        out.push_back(a + (b - a) * (float(k) + f) / kSamples);
    }
    out.front() = a;
    out.back() = b;
    return out;
}

int countForDensity(float a, float b, const std::function<float(float)>& density) {
    float total = 0;
    for (int k = 0; k < 256; ++k) {
        total += density(a + (b - a) * (float(k) + 0.5f) / 256.0f) * (b - a) / 256.0f;
    }
    return std::max(2, static_cast<int>(std::lround(total)));
}

} // namespace

Dimensions dimensionsFor(const Appearance& a) {
    Dimensions d{};
    d.centre = glm::vec3(0.0f, -0.012f, -0.008f);
    d.skullX = 0.0780f * a.faceWidth;
    d.skullUp = 0.122f;
    d.skullDown = 0.150f * a.faceLength;
    d.skullFront = 0.100f;
    d.skullBack = 0.106f;
    d.jawTaper = 0.17f * (2.0f - a.jawWidth);
    d.eyeX = 0.0315f * a.eyeSpacing;
    d.eyeZ = 0.0705f;
    d.eyeRadius = 0.0120f;
    d.lidRadius = 0.0138f;
    d.eyeInner = d.eyeX - 0.0135f;
    d.eyeOuter = d.eyeX + 0.0145f;
    d.lidUp = 0.0048f;
    d.lidDown = 0.0036f;
    d.mouthY = -0.071f * a.faceLength;
    d.mouthHalfWidth = 0.0245f * a.mouthWidth;
    d.lipFullness = a.lipFullness;
    d.upperLipHeight = 0.0085f * a.lipFullness;
    d.lowerLipHeight = 0.0095f * a.lipFullness;
    d.noseLength = a.noseLength;
    d.noseWidth = a.noseWidth;
    d.noseTipY = -0.034f * a.faceLength * (0.6f + 0.4f * a.noseLength);
    d.chinY = -0.107f * a.faceLength;
    d.bottomY = -0.127f * a.faceLength;
    d.topY = 0.078f;
    d.jawHinge = glm::vec2(-0.022f, 0.004f);
    return d;
}

HeadModel::HeadModel(const Appearance& appearance)
    : dims_(dimensionsFor(appearance)) {
    buildSkin();
    buildBag();
    buildTeeth();
    buildTongue();
    buildEyes();
    buildEars();
    cacheRest();
    orientShells();
}

void HeadModel::cacheRest() {
    slitZ_ = faceZ(0.0f, dims_.mouthY, 0.5f);
    cache_.assign(vertices_.size(), glm::vec3(0.0f));
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
        const VertexInfo& v = vertices_[i];
        if (v.part == Part::Skin) {
            const float x = v.param.x, y = v.param.y;
            const float lidY = y + eyelidShift(x, y, v.eye != 0 ? v.side : 0, Controls{});
            cache_[i] = glm::vec3(lidY, faceZ(x, lidY, upperness(x, y, v.eye == 0 ? v.side : 0)), 0.0f);
        } else if (v.part == Part::MouthBag) {
            cache_[i] = bagRest(v);
        }
    }
}

void HeadModel::addShell(std::size_t firstIndex) {
    shells_.emplace_back(firstIndex, indices_.size());
}

void HeadModel::addClosedTube(std::uint32_t first, int rings, int around, std::uint32_t startPole,
                              std::uint32_t endPole) {
    const std::size_t shellStart = indices_.size();
    auto at = [&](int r, int a) { return first + std::uint32_t(r * around + a % around); };
    for (int a = 0; a < around; ++a) {
        addTriangle(startPole, at(0, a + 1), at(0, a));
        for (int r = 0; r + 1 < rings; ++r) {
            addTriangle(at(r, a), at(r, a + 1), at(r + 1, a + 1));
            addTriangle(at(r, a), at(r + 1, a + 1), at(r + 1, a));
        }
        addTriangle(endPole, at(rings - 1, a), at(rings - 1, a + 1));
    }
    addShell(shellStart);
}

void HeadModel::orientShells() {
    const std::vector<glm::vec3> p = evaluate({});
    for (const auto& [first, end] : shells_) {
        glm::vec3 centroid(0.0f);
        for (std::size_t i = first; i < end; ++i) {
            centroid += p[indices_[i]];
        }
        centroid /= float(end - first);
        float vote = 0.0f;
        for (std::size_t t = first; t < end; t += 3) {
            const glm::vec3 a = p[indices_[t]], b = p[indices_[t + 1]], c = p[indices_[t + 2]];
            vote += glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0f - centroid) > 0.0f ? 1.0f : -1.0f;
        }
        if (vote < 0.0f) {
            for (std::size_t t = first; t < end; t += 3) {
                std::swap(indices_[t + 1], indices_[t + 2]);
            }
        }
    }
}

std::uint32_t HeadModel::addVertex(Part part, glm::vec3 param, std::int8_t side, std::int8_t eye) {
    vertices_.push_back({part, side, eye, param});
    return static_cast<std::uint32_t>(vertices_.size() - 1);
}

void HeadModel::addTriangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    indices_.insert(indices_.end(), {a, b, c});
}

void HeadModel::beginPart(const char* name) {
    parts_.push_back({name, static_cast<std::uint32_t>(indices_.size()), 0, false});
}

void HeadModel::endPart() {
    parts_.back().indexCount = static_cast<std::uint32_t>(indices_.size()) - parts_.back().firstIndex;
}

void HeadModel::buildSkin() {
    const Dimensions& d = dims_;
    auto rowDensity = [&](float y) {
        const float spacing = 0.0036f - 0.0027f * gauss(y - d.mouthY, 0.011f) - 0.0025f * gauss(y, 0.010f) -
                              0.0016f * gauss(y - d.noseTipY + 0.008f, 0.007f);
        return 1.0f / spacing;
    };
    const float keys[] = {d.bottomY, d.mouthY, 0.0f, d.topY};
    int counts[3];
    for (int s = 0; s < 3; ++s) {
        counts[s] = countForDensity(keys[s], keys[s + 1], rowDensity);
    }
    // Rows + columns even, so the patch's edge loop has a multiple of 4 vertices (the rings halve it twice).
    if ((counts[0] + counts[1] + counts[2] + 1 + kColumns) % 2 != 0) {
        ++counts[2];
    }
    for (int s = 0; s < 3; ++s) {
        std::vector<float> ys = placeByDensity(keys[s], keys[s + 1], counts[s], rowDensity);
        if (s == 0) {
            rowY_.push_back(ys[0]);
        }
        rowY_.insert(rowY_.end(), ys.begin() + 1, ys.end());
        if (s == 0) {
            mouthRow_ = static_cast<int>(rowY_.size()) - 1;
        } else if (s == 1) {
            eyeRow_ = static_cast<int>(rowY_.size()) - 1;
        }
    }
    const int rows = static_cast<int>(rowY_.size());
    for (float y : rowY_) {
        rowHalfWidth_.push_back(patchHalfWidth(y));
    }
    for (int i = 0; i < kColumns; ++i) {
        const float u = -1.0f + 2.0f * float(i) / float(kColumns - 1);
        columnFraction_.push_back(u * (0.62f + 0.38f * u * u));
    }
    auto nearestColumn = [&](int row, float x) {
        int best = 0;
        for (int i = 1; i < kColumns; ++i) {
            if (std::abs(rowHalfWidth_[row] * columnFraction_[i] - x) <
                std::abs(rowHalfWidth_[row] * columnFraction_[best] - x)) {
                best = i;
            }
        }
        return best;
    };
    mouthLeft_ = nearestColumn(mouthRow_, d.mouthHalfWidth);
    mouthRight_ = kColumns - 1 - mouthLeft_;
    eyeInnerColumn_ = {nearestColumn(eyeRow_, d.eyeInner), kColumns - 1 - nearestColumn(eyeRow_, d.eyeInner)};
    eyeOuterColumn_ = {nearestColumn(eyeRow_, d.eyeOuter), kColumns - 1 - nearestColumn(eyeRow_, d.eyeOuter)};

    auto slitOf = [&](int i, int j) -> std::int8_t {
        if (j == mouthRow_ && i > mouthRight_ && i < mouthLeft_) {
            return 2;
        }
        if (j == eyeRow_) {
            if (i > eyeInnerColumn_[0] && i < eyeOuterColumn_[0]) {
                return 1;
            }
            if (i > eyeOuterColumn_[1] && i < eyeInnerColumn_[1]) {
                return -1;
            }
        }
        return 0;
    };

    std::vector<std::uint32_t> grid(std::size_t(rows) * kColumns), lower(std::size_t(rows) * kColumns);
    for (int j = 0; j < rows; ++j) {
        for (int i = 0; i < kColumns; ++i) {
            const glm::vec3 param(rowHalfWidth_[j] * columnFraction_[i], rowY_[j], 0.0f);
            const std::int8_t slit = slitOf(i, j);
            const std::int8_t eye = slit == 2 ? 0 : slit;
            const std::size_t k = std::size_t(j) * kColumns + i;
            grid[k] = addVertex(Part::Skin, param, slit ? 1 : 0, eye);
            lower[k] = slit ? addVertex(Part::Skin, param, -1, eye) : grid[k];
        }
    }
    for (int i = mouthRight_; i <= mouthLeft_; ++i) {
        const std::size_t k = std::size_t(mouthRow_) * kColumns + i;
        slitUpper_.push_back(grid[k]);
        slitLower_.push_back(lower[k]);
    }

    // Around the eyes the lids' skin can be seen from behind, through the gap at the eye's corners: those
    // triangles go to a double-sided part of their own.
    std::vector<std::uint32_t> lids;
    auto nearEye = [&](std::uint32_t v) {
        const glm::vec3 p = vertices_[v].param;
        return std::abs(std::abs(p.x) - d.eyeX) < 0.022f && std::abs(p.y) < 0.016f;
    };
    beginPart("skin");
    const int centre = kColumns / 2;
    for (int j = 0; j + 1 < rows; ++j) {
        for (int i = 0; i + 1 < kColumns; ++i) {
            // The quad's bottom row uses upper copies of a slit, its top row the lower copies.
            const std::uint32_t a = grid[std::size_t(j) * kColumns + i];
            const std::uint32_t b = grid[std::size_t(j) * kColumns + i + 1];
            const std::uint32_t c = lower[std::size_t(j + 1) * kColumns + i + 1];
            const std::uint32_t e = lower[std::size_t(j + 1) * kColumns + i];
            const std::uint32_t quad[2][3] = {{a, b, i < centre ? e : c}, {i < centre ? b : a, c, e}};
            for (const auto& t : quad) {
                if (nearEye(t[0]) && nearEye(t[1]) && nearEye(t[2])) {
                    lids.insert(lids.end(), {t[0], t[1], t[2]});
                } else {
                    addTriangle(t[0], t[1], t[2]);
                }
            }
        }
    }

    // The rest of the head: rings from the patch's edge back to a pole behind the head, meridians through
    // each edge vertex, on the skull-and-neck surface.
    std::vector<std::uint32_t> loop;
    for (int i = 0; i < kColumns; ++i) {
        loop.push_back(grid[i]);
    }
    for (int j = 1; j < rows; ++j) {
        loop.push_back(grid[std::size_t(j) * kColumns + kColumns - 1]);
    }
    for (int i = kColumns - 2; i >= 0; --i) {
        loop.push_back(grid[std::size_t(rows - 1) * kColumns + i]);
    }
    for (int j = rows - 2; j >= 1; --j) {
        loop.push_back(grid[std::size_t(j) * kColumns]);
    }
    VKFACE_CHECK(loop.size() % 4 == 0);

    auto onSurface = [&](const glm::vec3& dir) {
        float lo = 0.0f, hi = 0.45f;
        for (int it = 0; it < 40; ++it) {
            const float mid = 0.5f * (lo + hi);
            (insideHead(d.centre + mid * dir) ? lo : hi) = mid;
        }
        return d.centre + lo * dir;
    };
    std::vector<glm::vec3> edge;
    for (std::uint32_t v : loop) {
        const glm::vec3 p = vertices_[v].param;
        edge.push_back(glm::vec3(p.x, p.y, surfaceZ(p.x, p.y)));
    }
    auto orientedStrip = [&](std::size_t first) {
        // Faces point away from the skull's centre; flip the strip just added if it came out inward.
        glm::vec3 sum(0.0f);
        std::vector<glm::vec3> pos;
        for (std::size_t t = first; t < indices_.size(); t += 3) {
            auto at = [&](std::uint32_t id) {
                const VertexInfo& v = vertices_[id];
                return v.part == Part::SkinRing ? v.param
                                                : glm::vec3(v.param.x, v.param.y, surfaceZ(v.param.x, v.param.y));
            };
            const glm::vec3 a = at(indices_[t]), b = at(indices_[t + 1]), c = at(indices_[t + 2]);
            sum += glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0f - d.centre) > 0 ? glm::vec3(1) : glm::vec3(-1);
        }
        if (sum.x < 0) {
            for (std::size_t t = first; t < indices_.size(); t += 3) {
                std::swap(indices_[t + 1], indices_[t + 2]);
            }
        }
    };
    std::vector<std::uint32_t> previous = loop;
    std::size_t previousStep = 1;
    for (int k = 1; k <= kRings + 1; ++k) {
        const std::size_t stripStart = indices_.size();
        if (k == kRings + 1) {
            const std::uint32_t pole = addVertex(Part::SkinRing, onSurface(glm::vec3(0.0f, 0.0f, -1.0f)));
            for (std::size_t m = 0; m < previous.size(); ++m) {
                addTriangle(previous[m], previous[(m + 1) % previous.size()], pole);
            }
            orientedStrip(stripStart);
            break;
        }
        const std::size_t step = k <= 2 ? 2 : 4;
        const float t = std::pow(float(k) / float(kRings + 1), 1.25f);
        std::vector<std::uint32_t> ring;
        for (std::size_t m = 0; m < loop.size(); m += step) {
            const glm::vec3 dir0 = glm::normalize(edge[m] - d.centre);
            const float alpha0 = std::acos(std::clamp(dir0.z, -1.0f, 1.0f));
            const float psi = std::atan2(dir0.y, dir0.x);
            const float alpha = alpha0 + (kPi - alpha0) * t;
            const glm::vec3 dir(std::sin(alpha) * std::cos(psi), std::sin(alpha) * std::sin(psi), std::cos(alpha));
            ring.push_back(addVertex(Part::SkinRing, onSurface(dir)));
        }
        const std::size_t n = ring.size();
        if (step == previousStep * 2) {
            // Halving: two edges of the outer ring meet one of the inner.
            for (std::size_t m = 0; m < n; ++m) {
                const std::uint32_t a0 = previous[2 * m], a1 = previous[2 * m + 1],
                                    a2 = previous[(2 * m + 2) % previous.size()];
                const std::uint32_t b0 = ring[m], b1 = ring[(m + 1) % n];
                addTriangle(a0, a1, b0);
                addTriangle(a1, b1, b0);
                addTriangle(a1, a2, b1);
            }
        } else {
            for (std::size_t m = 0; m < n; ++m) {
                const std::uint32_t a0 = previous[m], a1 = previous[(m + 1) % n];
                const std::uint32_t b0 = ring[m], b1 = ring[(m + 1) % n];
                addTriangle(a0, a1, b1);
                addTriangle(a0, b1, b0);
            }
        }
        orientedStrip(stripStart);
        previous = std::move(ring);
        previousStep = step;
    }
    endPart();
    beginPart("eyelids");
    indices_.insert(indices_.end(), lids.begin(), lids.end());
    endPart();
    parts_.back().doubleSided = true;
}

bool HeadModel::insideHead(const glm::vec3& p) const {
    const Dimensions& d = dims_;
    const float ax = d.skullX * (1.0f - d.jawTaper * smoothstep(-0.02f, -0.13f, p.y));
    const float ay = p.y > d.centre.y ? d.skullUp : d.skullDown;
    const float az = p.z > d.centre.z ? d.skullFront : d.skullBack;
    const glm::vec3 q = p - d.centre;
    const float skull = (q.x / ax) * (q.x / ax) + (q.y / ay) * (q.y / ay) + (q.z / az) * (q.z / az);
    const float neckRadial =
        (p.x / kNeckX) * (p.x / kNeckX) + ((p.z - kNeckZ) / kNeckDepth) * ((p.z - kNeckZ) / kNeckDepth);
    const float neckVertical = std::pow((p.y - kNeckMidY) / kNeckHalfHeight, 8.0f);
    return skull < 1.0f || std::max(neckRadial, neckVertical) < 1.0f;
}

float HeadModel::baseZ(float x, float y) const {
    const Dimensions& d = dims_;
    float z = -1.0f;
    const float ax = d.skullX * (1.0f - d.jawTaper * smoothstep(-0.02f, -0.13f, y));
    const float ay = y > d.centre.y ? d.skullUp : d.skullDown;
    const float t = 1.0f - (x / ax) * (x / ax) - ((y - d.centre.y) / ay) * ((y - d.centre.y) / ay);
    if (t > 0.0f) {
        z = d.centre.z + d.skullFront * std::sqrt(t);
    }
    const float radial = 1.0f - (x / kNeckX) * (x / kNeckX);
    if (radial > 0.0f && std::pow((y - kNeckMidY) / kNeckHalfHeight, 8.0f) < 1.0f) {
        z = std::max(z, kNeckZ + kNeckDepth * std::sqrt(radial));
    }
    return z;
}

float HeadModel::surfaceZ(float x, float y) const {
    return faceZ(x, y, upperness(x, y, 0));
}

Landmarks HeadModel::landmarks() const {
    const Dimensions& d = dims_;
    Landmarks l;
    l.mouth = glm::vec3(0.0f, d.mouthY, faceZ(0.0f, d.mouthY, 0.5f));
    const float eyeCentreX = 0.5f * (d.eyeInner + d.eyeOuter);
    l.leftEye = glm::vec3(eyeCentreX, 0.0f, d.eyeZ + d.eyeRadius);
    l.rightEye = glm::vec3(-eyeCentreX, 0.0f, d.eyeZ + d.eyeRadius);
    l.pivot = glm::vec3(0.0f, -0.08f, -0.02f);
    l.leftEyeball = glm::vec3(d.eyeX, 0.0f, d.eyeZ);
    l.rightEyeball = glm::vec3(-d.eyeX, 0.0f, d.eyeZ);
    l.headHeight = d.centre.y + d.skullUp - d.bottomY;
    return l;
}

void HeadModel::buildBag() {
    bagRows_ = kBagRows;
    const int columns = static_cast<int>(slitUpper_.size());
    std::vector<std::vector<std::uint32_t>> ids(columns);
    for (int c = 0; c < columns; ++c) {
        ids[c].push_back(slitUpper_[c]);
        for (int r = 1; r < kBagRows; ++r) {
            ids[c].push_back(addVertex(Part::MouthBag, glm::vec3(float(c), float(r) / kBagRows, 0.0f)));
        }
        ids[c].push_back(slitLower_[c]);
    }
    beginPart("inner mouth");
    for (int c = 0; c + 1 < columns; ++c) {
        for (int r = 0; r < kBagRows; ++r) {
            const std::uint32_t a = ids[c][r], b = ids[c + 1][r], e = ids[c][r + 1], f = ids[c + 1][r + 1];
            if (a == e || b == f) {
                continue;
            }
            addTriangle(a, e, b);
            addTriangle(b, e, f);
        }
    }
    // Side walls: each corner column's loop closed by a fan around its middle.
    for (int c : {0, columns - 1}) {
        const std::uint32_t hub = addVertex(Part::MouthBag, glm::vec3(float(c), 0.5f, 1.0f));
        for (int r = 0; r < kBagRows; ++r) {
            if (c == 0) {
                addTriangle(ids[c][r], hub, ids[c][r + 1]);
            } else {
                addTriangle(ids[c][r], ids[c][r + 1], hub);
            }
        }
    }
    endPart();
    parts_.back().doubleSided = true;
}

std::vector<glm::vec3> HeadModel::evaluate(const Controls& c) const {
    std::vector<glm::vec3> out(vertices_.size());
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
        const VertexInfo& v = vertices_[i];
        switch (v.part) {
        case Part::Skin:
        case Part::SkinRing:
            out[i] = skinPosition(i, c);
            break;
        case Part::UpperTeeth:
        case Part::UpperGum:
        case Part::Eye:
        case Part::EyeSocket:
        case Part::Ear:
            out[i] = v.param;
            break;
        case Part::LowerTeeth:
        case Part::LowerGum:
            out[i] = jawTransform(v.param, 1.0f, c);
            break;
        case Part::Tongue:
            out[i] = tonguePosition(v, c);
            break;
        case Part::MouthBag:
            out[i] = bagPosition(i, c);
            break;
        }
    }
    return out;
}

} // namespace vkface::renderer::head
