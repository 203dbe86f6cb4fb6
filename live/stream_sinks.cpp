#include "live/stream_sinks.hpp"

#include "stream/one_euro.hpp"
#include "stream/osc_sender.hpp"
#include "stream/raw_udp.hpp"

#include <fmt/format.h>

#include <memory>

namespace vkface::live {

namespace {

template <class Sender>
class SenderSink final : public WeightSink {
public:
    SenderSink(std::string name, Sender sender)
        : name_(std::move(name))
        , sender_(std::move(sender)) {}
    std::string name() const override { return name_; }
    bool sends() const override { return true; }
    Result<void> write(const WeightRecord& r) override {
        sender_.send(std::span<const float, rig::kShapeCount>(r.weights), r.time);
        return {};
    }

private:
    std::string name_;
    Sender sender_;
};

Result<stream::Endpoint> endpoint(const std::string& text, std::uint16_t defaultPort) {
    if (text.empty()) {
        return stream::Endpoint{"127.0.0.1", defaultPort};
    }
    return stream::parseEndpoint(text);
}

Result<std::unique_ptr<WeightSink>> oscSink(const std::string& text, stream::OscScheme scheme, std::uint16_t port,
                                            const std::string& mapping) {
    VKFACE_ASSIGN(stream::Endpoint to, endpoint(text, port));
    VKFACE_ASSIGN(stream::OscSender sender,
                  stream::OscSender::create({.scheme = scheme, .to = to, .mappingFile = mapping}));
    std::string name = fmt::format("OSC ({}) to {}", stream::oscSchemeName(scheme), to.describe());
    return std::unique_ptr<WeightSink>(std::make_unique<SenderSink<stream::OscSender>>(name, std::move(sender)));
}

} // namespace

Result<void> addStreamSinks(const StreamOutputs& o, std::vector<std::unique_ptr<WeightSink>>& sinks) {
    if (o.babble) {
        VKFACE_ASSIGN(auto sink, oscSink(*o.babble, stream::OscScheme::Babble, stream::kBabblePort, o.oscMapping));
        sinks.push_back(std::move(sink));
    }
    if (o.vrchat) {
        VKFACE_ASSIGN(auto sink, oscSink(*o.vrchat, stream::OscScheme::VrchatV2, stream::kVrchatPort, o.oscMapping));
        sinks.push_back(std::move(sink));
    }
    if (o.udp) {
        VKFACE_ASSIGN(stream::Endpoint to, endpoint(*o.udp, stream::kDefaultRawPort));
        VKFACE_ASSIGN(stream::RawUdpSender sender, stream::RawUdpSender::create({.to = to}));
        sinks.push_back(
            std::make_unique<SenderSink<stream::RawUdpSender>>("raw UDP to " + to.describe(), std::move(sender)));
    }
    return {};
}

Result<OutputFilter> outputFilter(const ShapingSpec& spec) {
    stream::OneEuroParams params{.minCutoff = spec.minCutoff, .beta = spec.beta, .dCutoff = 1.0};
    VKFACE_TRY(stream::checkOneEuroParams(params));
    // Per part of the weights (each on its own camera's clock), one shaper with smoothing and one without.
    std::vector<stream::OutputShaper> shapers;
    for (int i = 0; i < 4; ++i) {
        const bool smoothed = i % 2 == 1;
        VKFACE_ASSIGN(stream::OutputShaper s,
                      stream::OutputShaper::create(
                          {.smoothing = smoothed ? std::optional(params) : std::nullopt, .remapFile = spec.remapFile}));
        shapers.push_back(std::move(s));
    }
    // Smoothing turned on after a pause resumes from old state, which the filter's long first interval
    // lets through almost unfiltered: no jump to undo.
    auto shared = std::make_shared<std::vector<stream::OutputShaper>>(std::move(shapers));
    return OutputFilter([shared](RigWeights& w, double t, bool smoothing, WeightPart part) {
        const std::size_t i = (part == WeightPart::Eye ? 2 : 0) + (smoothing ? 1 : 0);
        (*shared)[i].apply(std::span<float, rig::kShapeCount>(w), t);
    });
}

} // namespace vkface::live
