// The wearer's rest reference in the face model (face_model.hpp): its set-up and the host's part of the rule
// around each mouth submission; face_model.cpp records its dispatches in the mouth step.
#include "face/face_model_rest.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <fmt/ranges.h>

namespace vkface::face {

Result<void> FaceModel::setUpRest(const graph::Graph& neutral) {
    // The reference is kept at the mouth's preprocessed sizes (3 channels), which the neutral network must take.
    // Checked on the graph, before anything is compiled.
    std::array<Shape, 2> shapes;
    for (const bool large : {true, false}) {
        const Shape mouth{1, 3, large ? config_.largeHeight : config_.smallHeight,
                          large ? config_.largeWidth : config_.smallWidth};
        shapes[large ? 0 : 1] = mouth;
        const std::vector<std::int64_t> expected{mouth.n, mouth.c, mouth.h, mouth.w};
        for (const std::string& name : {frameInput(false, large), restInput(large)}) {
            const auto in = std::find_if(neutral.inputs.begin(), neutral.inputs.end(),
                                         [&](const graph::ValueInfo& v) { return v.name == name; });
            if (in == neutral.inputs.end()) {
                return makeError(fmt::format("the neutral network says it takes the rest reference but has no input "
                                             "{}: rebuild it with vkface train --network neutral --rest",
                                             name));
            }
            if (in->dims != expected) {
                return makeError(fmt::format(
                    "the neutral network's input {} is {} but the mouth network's preprocessed {} frame is {}: a "
                    "neutral network with the rest reference must take the mouth network's input sizes (train it "
                    "with the mouth network's vkface train --inputs, or give the model a matching pair)",
                    name, fmt::join(in->dims, "x"), large ? "large" : "small", toString(mouth)));
            }
        }
    }
    auto rest = std::make_unique<Rest>();
    VKFACE_ASSIGN(rest->op, ops::RestReference::create(*device_, "rest reference"));
    for (const bool large : {true, false}) {
        const char* scale = large ? "large" : "small";
        const std::size_t i = large ? 0 : 1;
        VKFACE_ASSIGN(rest->reference[i],
                      Tensor::create(*device_, {shapes[i]}, fmt::format("rest reference {}", scale)));
        VKFACE_ASSIGN(rest->input[i],
                      Tensor::create(*device_, {shapes[i]}, fmt::format("rest reference {}, as read", scale)));
    }
    rest_ = std::move(rest);
    return setRest(options_.rest);
}

Result<void> FaceModel::setRest(const RestReferenceOptions& options) {
    if (rest_) {
        // Checks the values; the restart is set again before each mouth step.
        VKFACE_TRY(rest_->op.setControls({.rate = options.rate, .threshold = options.threshold, .restart = true}));
    }
    options_.rest = options;
    return {};
}

Result<bool> FaceModel::beforeMouthStep() {
    if (!rest_) {
        return false;
    }
    // A history's first frame always starts the reference (resetHistory too).
    const bool restart = rest_->state.restart || mouthFrame_ == 0;
    VKFACE_TRY(
        rest_->op.setControls({.rate = options_.rest.rate, .threshold = options_.rest.threshold, .restart = restart}));
    return restart;
}

void FaceModel::afterMouthStep(bool restarted) {
    if (!rest_) {
        return;
    }
    if (restarted) {
        rest_->state.still = 0;
    }
    advanceRestState(static_cast<const float*>(mouthOutput_.mapped())[57], options_.rest, rest_->state);
}

Result<void> FaceModel::readRestInputs(std::map<std::string, std::vector<float>>& inputs) const {
    if (rest_) {
        VKFACE_ASSIGN(inputs[restInput(true)], rest_->input[0].download());
        VKFACE_ASSIGN(inputs[restInput(false)], rest_->input[1].download());
    }
    return {};
}

std::uint64_t FaceModel::restMemory() const {
    if (!rest_) {
        return 0;
    }
    std::uint64_t bytes = rest_->op.controlBytes();
    for (const std::array<Tensor, 2>* tensors : {&rest_->reference, &rest_->input}) {
        for (const Tensor& t : *tensors) {
            bytes += t.buffer().size();
        }
    }
    return bytes;
}

Result<std::map<std::string, std::vector<float>>> FaceModel::readRestReference() const {
    if (!rest_) {
        return makeError("this model's neutral network takes no rest reference (its configuration has rest off)");
    }
    if (mouthRun_ == 0) {
        return makeError("no mouth frame has run yet: the rest reference starts at the first");
    }
    std::map<std::string, std::vector<float>> out;
    VKFACE_ASSIGN(out[restInput(true)], rest_->reference[0].download());
    VKFACE_ASSIGN(out[restInput(false)], rest_->reference[1].download());
    return out;
}

} // namespace vkface::face
