// The face model of this build, on a device of its own, fed the frames an application fed the installed library
// (examples/face_tracker.cpp --out): the weights must be the same, bit for bit (same driver, same kernels).
//   library_reference MODELS_DIR OUT_DIR    (OUT_DIR holds frames.txt, frames.bin and weights.bin)
// Exit status 0 when every frame's 57 weights are equal, 1 otherwise or on any error.
#include "engine/device.hpp"
#include "engine/onnx.hpp"
#include "face/face_model.hpp"

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <sstream>

using namespace vkface;

namespace {

struct Camera {
    ops::PixelFormat format;
    std::uint32_t width = 0, height = 0;
};

Result<void> run(const std::filesystem::path& models, const std::filesystem::path& out) {
    std::ifstream text(out / "frames.txt");
    std::string name, format;
    Camera mouth{ops::PixelFormat::Rgb8}, eye{ops::PixelFormat::Gray8};
    int frames = 0;
    if (!(text >> name >> format >> mouth.width >> mouth.height) || name != "mouth" || format != "rgb8" ||
        !(text >> name >> format >> eye.width >> eye.height) || name != "eye" || format != "gray8" ||
        !(text >> name >> frames) || name != "frames" || frames < 1) {
        return makeError(
            fmt::format("{} does not describe rgb8 mouth and gray8 eye frames", (out / "frames.txt").string()));
    }
    const std::size_t mouthBytes = std::size_t(mouth.width) * mouth.height * 3,
                      eyeBytes = std::size_t(eye.width) * eye.height;
    std::ifstream framesIn(out / "frames.bin", std::ios::binary), weightsIn(out / "weights.bin", std::ios::binary);

    std::uint64_t validationMessages = 0;
    DeviceOptions deviceOptions;
    deviceOptions.validation = Validation::Synchronization;
    deviceOptions.onValidationMessage = [&](const ValidationMessage& m) {
        ++validationMessages;
        std::fprintf(stderr, "library_reference: validation: %s\n", m.text.c_str());
    };
    VKFACE_ASSIGN(std::unique_ptr<DeviceContext> device, DeviceContext::create(deviceOptions));
    face::FaceNetworks networks;
    VKFACE_ASSIGN(networks.mouth, loadOnnx(models / "mouth.onnx"));
    VKFACE_ASSIGN(networks.neutral, loadOnnx(models / "neutral.onnx"));
    VKFACE_ASSIGN(networks.eye, loadOnnx(models / "eye.onnx"));
    face::FaceModelOptions options;
    options.mouth.layout = ops::FrameLayout{.format = mouth.format, .width = mouth.width, .height = mouth.height};
    options.eye.layout = ops::FrameLayout{.format = eye.format, .width = eye.width, .height = eye.height};
    VKFACE_ASSIGN(std::unique_ptr<face::FaceModel> model,
                  face::FaceModel::create(*device, std::move(networks), options));

    std::vector<std::uint8_t> mouthFrame(mouthBytes), eyeFrame(eyeBytes);
    std::vector<float> expected(57);
    int differing = 0;
    double maxDifference = 0;
    for (int f = 0; f < frames; ++f) {
        framesIn.read(reinterpret_cast<char*>(mouthFrame.data()), std::streamsize(mouthBytes));
        framesIn.read(reinterpret_cast<char*>(eyeFrame.data()), std::streamsize(eyeBytes));
        weightsIn.read(reinterpret_cast<char*>(expected.data()), std::streamsize(expected.size() * sizeof(float)));
        if (!framesIn || !weightsIn) {
            return makeError(fmt::format("{} holds fewer than {} frames", out.string(), frames));
        }
        VKFACE_TRY(model->setFrames(mouthFrame, eyeFrame));
        VKFACE_TRY(model->step());
        VKFACE_ASSIGN(std::vector<float> weights, model->readWeights());
        for (std::size_t i = 0; i < weights.size(); ++i) {
            maxDifference = std::max(maxDifference, std::abs(double(weights[i]) - expected[i]));
            if (weights[i] != expected[i]) {
                ++differing;
            }
        }
    }
    std::printf("library_reference: %d frames, %d weights differ, largest difference %g\n", frames, differing,
                maxDifference);
    if (validationMessages > 0) {
        return makeError(fmt::format("{} validation messages", validationMessages));
    }
    if (differing > 0) {
        return makeError("the installed library's weights differ from this build's face model");
    }
    return {};
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: library_reference MODELS_DIR OUT_DIR\n");
        return 2;
    }
    if (Result<void> r = run(argv[1], argv[2]); !r) {
        std::fprintf(stderr, "library_reference: %s\n", r.error().message.c_str());
        return 1;
    }
    return 0;
}
