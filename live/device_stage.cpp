#include "live/device_stage.hpp"

#include <fmt/format.h>

namespace vkface::live {

Result<std::unique_ptr<DeviceStage>> DeviceStage::create(const DeviceOptions& device, const PipelineOptions& options,
                                                         const renderer::Avatar* avatar, LiveWindow* window) {
    std::unique_ptr<DeviceStage> s(new DeviceStage);
    s->options_ = &options;
    s->avatar_ = avatar;
    DeviceOptions asked = device;
    asked.secondQueue = asked.secondQueue || options.eyeApart;
    VKFACE_ASSIGN(s->opened_, openDeviceWithFallback(asked));
    s->eyePath_ = "the first device's queue, with the mouth and the render";
    if (options.eyeApart) {
        if (Result<std::unique_ptr<DeviceContext>> second = s->opened_.device->openSecondPath(); second) {
            s->eyeDevice_ = std::move(*second);
            s->eyePath_ = s->eyeDevice_->secondPath() == SecondPath::Queue
                              ? "a second queue of the device, beside the mouth's and the render's"
                              : "a second device on the same physical device (it has one queue), beside the "
                                "mouth's and the render's";
        } else {
            s->eyePath_ += fmt::format(" (a second queue or device could not be opened: {})", second.error().message);
        }
    }
    if (avatar) {
        VKFACE_ASSIGN(renderer::GpuAvatar gpu,
                      renderer::GpuAvatar::create(*s->opened_.device, avatar->mesh, avatar->rig.matrix));
        s->gpu_.emplace(std::move(gpu));
        if (!options.video.path.empty()) {
            VKFACE_ASSIGN(renderer::OffscreenRenderer r,
                          renderer::OffscreenRenderer::create(*s->opened_.device, *s->gpu_, options.render.width,
                                                              options.render.height));
            s->renderer_.emplace(std::move(r));
        }
        if (window) {
            VKFACE_TRY(window->attach(*s->opened_.device, *s->gpu_));
            s->window_ = window;
        }
    }
    return s;
}

DeviceStage::~DeviceStage() {
    // The renderer and model go before the avatar's buffers and the device (member order does the rest).
    if (window_) {
        window_->detach();
    }
    model_.reset();
    renderer_.reset();
    gpu_.reset();
}

namespace {

ops::FrameLayout layoutOf(const capture::Frame& f) {
    return ops::FrameLayout{.format = static_cast<ops::PixelFormat>(f.format),
                            .width = f.width,
                            .height = f.height,
                            .rowBytes = f.rowBytes,
                            .byteOffset = 0};
}

} // namespace

bool DeviceStage::sameLayout(const ops::FrameLayout& l, const capture::Frame& f) {
    return l.format == static_cast<ops::PixelFormat>(f.format) && l.width == f.width && l.height == f.height &&
           l.stride() == f.rowBytes;
}

bool DeviceStage::fitsMouth(const capture::Frame& mouth) const {
    return model_ && sameLayout(mouthLayout_, mouth);
}

bool DeviceStage::fitsEye(const capture::Frame& eye) const {
    return model_ && sameLayout(eyeLayout_, eye);
}

std::optional<DeviceStage::Layouts> DeviceStage::layouts() const {
    if (!model_) {
        return std::nullopt;
    }
    return Layouts{mouthLayout_, eyeLayout_};
}

Result<void> DeviceStage::ensureModel(const capture::Frame& mouth, const capture::Frame& eye) {
    return ensureModel(layoutOf(mouth), layoutOf(eye));
}

Result<void> DeviceStage::ensureModel(const ops::FrameLayout& mouth, const ops::FrameLayout& eye) {
    if (model_) {
        return {};
    }
    if (mouth.format == ops::PixelFormat::Gray8) {
        return makeError("the mouth camera delivers gray frames; the mouth network needs colour (RGB) frames");
    }
    VKFACE_ASSIGN(face::FaceNetworks networks, options_->networks());
    face::FaceModelOptions o;
    o.precision = options_->precision;
    o.mouth.layout = mouth;
    o.eye.layout = eye;
    o.eyeDevice = eyeDevice_.get();
    VKFACE_ASSIGN(model_, face::FaceModel::create(*opened_.device, std::move(networks), o));
    mouthLayout_ = o.mouth.layout;
    eyeLayout_ = o.eye.layout;
    gateVersion_ = ~std::uint64_t(0);
    return {};
}

Result<void> applyGate(DeviceStage& stage, const Controls& controls) {
    const std::uint64_t version = controls.gateVersion();
    if (!stage.model_ || version == stage.gateVersion_) {
        return {};
    }
    VKFACE_TRY(stage.model_->setGate(controls.gate()));
    stage.gateVersion_ = version;
    return {};
}

Result<void> DeviceStage::show(const glm::quat& head, const RigWeights* hostWeights) {
    VKFACE_CHECK(window_ && model_);
    const TensorView w = model_->weights();
    return window_->draw(avatar_->mesh, options_->render.view, head, {w.buffer, w.offset},
                         hostWeights ? std::span<const float>(*hostWeights) : std::span<const float>());
}

Result<renderer::Image> DeviceStage::render(const glm::quat& head, const RigWeights* hostWeights) {
    VKFACE_CHECK(renderer_ && model_);
    if (hostWeights) {
        renderer_->setWeights(*hostWeights);
    } else {
        const TensorView w = model_->weights();
        renderer_->bindWeights({w.buffer, w.offset});
    }
    renderer::ViewSpec view;
    view.kind = options_->render.view;
    view.pose.rotation = head;
    return renderer_->render(renderer::frameSetup(view, avatar_->mesh, renderer_->width(), renderer_->height()));
}

} // namespace vkface::live
