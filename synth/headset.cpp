#include "synth/headset.hpp"

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace vkface::synth {

namespace {

std::uint64_t mix(std::uint64_t x) { // splitmix64's finaliser: every input bit reaches every output bit
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Adds zero-mean noise of standard deviation `sigma` (in 0..1 units) to every sample: the sum of four
// 16-bit uniforms (nearly Gaussian, and exact integer arithmetic, so the same on every machine).
void addNoise(renderer::Image& image, float sigma, std::uint64_t seed) {
    if (sigma <= 0) {
        return;
    }
    // Four uniforms on [0, 65535] have variance 4 · 65536² / 12; scale to sigma · 255.
    const float scale = sigma * 255.0f / (65535.0f * std::sqrt(4.0f / 12.0f));
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        const std::uint64_t h = mix(seed ^ mix(i));
        const std::int64_t sum =
            static_cast<std::int64_t>((h & 0xFFFF) + ((h >> 16) & 0xFFFF) + ((h >> 32) & 0xFFFF) + (h >> 48)) -
            2 * 65535;
        const float v = static_cast<float>(image.pixels[i]) + scale * static_cast<float>(sum);
        image.pixels[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
    }
}

class RenderedHeadset final : public SyntheticHeadset {
public:
    RenderedHeadset(const Identity& identity, const SessionConditions& conditions, const HeadsetOptions& options)
        : identity_(identity)
        , conditions_(conditions)
        , options_(options) {}

    Result<void> create(DeviceContext& device) {
        renderer::AvatarOptions avatarOptions;
        avatarOptions.appearance = identity_.appearance;
        VKFACE_ASSIGN(avatar_, renderer::loadAvatar("reference", avatarOptions));
        VKFACE_ASSIGN(gpu_, renderer::GpuAvatar::create(device, avatar_.mesh, avatar_.rig.matrix));
        for (Camera camera : {Camera::Mouth, Camera::Eye}) {
            const CameraSize& size = sizeOf(camera);
            if (size.width == 0 || size.height == 0 || !(size.fieldScale >= 1.0f && size.fieldScale <= 4.0f)) {
                return makeError(fmt::format("the {} camera's size {}x{} (field scale {}) is not one to render: it "
                                             "needs a width and height, and a field scale in [1, 4]",
                                             cameraName(camera), size.width, size.height, size.fieldScale));
            }
            VKFACE_ASSIGN(renderers_[static_cast<int>(camera)],
                          renderer::OffscreenRenderer::create(device, gpu_, size.width, size.height));
        }
        return {};
    }

    Result<renderer::Image> frame(Camera camera, const Moment& moment, std::uint64_t frameIndex) override {
        const CameraSize& size = sizeOf(camera);
        renderer::ViewSpec view;
        view.kind = camera == Camera::Mouth ? renderer::ViewKind::Mouth : renderer::ViewKind::Eye;
        view.eye = options_.eyeSide;
        view.pose.rotation = moment.head;
        view.gaze = moment.gaze;
        view.slippage = slippageAt(conditions_, moment.progress);
        view.lighting = conditions_.lighting;
        renderer::FrameSetup setup = renderer::frameSetup(view, avatar_.mesh, size.width, size.height);
        // A wider field: shrink clip-space x and y about the image's centre.
        setup.uniforms.viewProj =
            glm::scale(glm::mat4(1.0f), glm::vec3(1.0f / size.fieldScale, 1.0f / size.fieldScale, 1.0f)) *
            setup.uniforms.viewProj;
        setup.uniforms.settings.x = conditions_.exposure;

        renderer::OffscreenRenderer& r = renderers_[static_cast<int>(camera)];
        r.setWeights(moment.weights);
        VKFACE_ASSIGN(renderer::Image image, r.render(setup));

        // The camera's own pixels under this rendered one.
        const double cameraPixels = camera == Camera::Mouth ? double(kMouthCameraWidth) * kMouthCameraHeight
                                                            : double(kEyeCameraWidth) * kEyeCameraHeight;
        const double rendered = double(size.width) * size.height / (double(size.fieldScale) * size.fieldScale);
        const float sigma = conditions_.noise / static_cast<float>(std::sqrt(std::max(cameraPixels / rendered, 1.0)));
        const std::uint64_t seed = mix((std::uint64_t(identity_.seed) << 32) ^ (std::uint64_t(options_.session) << 1) ^
                                       static_cast<std::uint64_t>(camera)) ^
                                   mix(frameIndex);
        addNoise(image, sigma, seed);
        return image;
    }

    const HeadsetOptions& options() const override { return options_; }

private:
    const CameraSize& sizeOf(Camera camera) const { return camera == Camera::Mouth ? options_.mouth : options_.eye; }

    Identity identity_;
    SessionConditions conditions_;
    HeadsetOptions options_;
    renderer::Avatar avatar_;
    renderer::GpuAvatar gpu_;
    renderer::OffscreenRenderer renderers_[2]; // by Camera; they borrow gpu_, so they are declared after it
};

} // namespace

const char* cameraName(Camera camera) {
    return camera == Camera::Mouth ? "mouth" : "eye";
}

renderer::Slippage slippageAt(const SessionConditions& conditions, double progress) {
    const float p = static_cast<float>(std::clamp(progress, 0.0, 1.0));
    const float eased = p * p * (3.0f - 2.0f * p);
    renderer::Slippage s = conditions.slippage;
    s.rotation += eased * conditions.slippageDrift.rotation;
    s.translation += eased * conditions.slippageDrift.translation;
    return s;
}

Result<std::unique_ptr<SyntheticHeadset>> SyntheticHeadset::create(DeviceContext& device, const Identity& identity,
                                                                   const SessionConditions& conditions,
                                                                   const HeadsetOptions& options) {
    auto headset = std::make_unique<RenderedHeadset>(identity, conditions, options);
    VKFACE_TRY(headset->create(device));
    return std::unique_ptr<SyntheticHeadset>(std::move(headset));
}

} // namespace vkface::synth
