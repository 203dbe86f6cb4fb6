#include "train/samples.hpp"

#include "rig/rig.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace vkface::train {

namespace {

constexpr std::uint32_t kOpCopies = 16;

bool passes(const synth::Sequence& s, SequenceFilter filter) {
    switch (filter) {
    case SequenceFilter::All:
        return true;
    case SequenceFilter::Training:
        return s.split == synth::Split::Training;
    case SequenceFilter::HeldOut:
        return s.split == synth::Split::HeldOut;
    }
    return false;
}

// The label column of each network output (the neutral network's is the neutral column: none here).
Result<std::vector<std::size_t>> targetColumns(const rig::LabelTable& labels, face::NetworkKind kind) {
    std::vector<std::size_t> columns;
    if (kind == face::NetworkKind::Neutral) {
        return columns;
    }
    for (const rig::Blendshape& s : kind == face::NetworkKind::MouthExpression ? rig::lowerFace() : rig::eyeRegion()) {
        const std::size_t shape = *rig::indexOf(s.name);
        auto it = std::find(labels.shapes.begin(), labels.shapes.end(), shape);
        if (it == labels.shapes.end()) {
            return makeError(fmt::format("the dataset's labels have no column for '{}', which the {} network predicts",
                                         s.name, face::kindName(kind)));
        }
        columns.push_back(static_cast<std::size_t>(it - labels.shapes.begin()));
    }
    return columns;
}

// The rest reference a training sample of frame `frame` is paired with: one of its sequence's neutral frames
// (`neutral`, in order) within kRestWindow frames of it, not itself, picked by a hash of the frame so that the
// samples are the same on every run; the nearest neutral frame where none is that near. Live, the reference is
// a running mean of recent frames called neutral (face/rest_reference.hpp): a neutral frame of the same session
// from a few seconds around t is what it stands for.
constexpr std::uint64_t kRestWindow = 300;

std::uint64_t restFrameFor(const std::vector<std::uint64_t>& neutral, std::uint64_t frame) {
    const auto lo = std::lower_bound(neutral.begin(), neutral.end(), frame > kRestWindow ? frame - kRestWindow : 0);
    const auto hi = std::upper_bound(neutral.begin(), neutral.end(), frame + kRestWindow);
    std::vector<std::uint64_t> near;
    for (auto it = lo; it != hi; ++it) {
        if (*it != frame) {
            near.push_back(*it);
        }
    }
    if (near.empty()) {
        const auto after = std::lower_bound(neutral.begin(), neutral.end(), frame);
        if (after == neutral.end()) {
            return neutral.back();
        }
        if (after == neutral.begin()) {
            return *after;
        }
        return *after - frame < frame - *(after - 1) ? *after : *(after - 1);
    }
    // splitmix64 of the frame index
    std::uint64_t z = frame + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return near[z % near.size()];
}

} // namespace

const std::vector<std::string>& segmentKinds() {
    static const std::vector<std::string> kinds{"neutral", "sentence", "expression", "eye-expression"};
    return kinds;
}

Result<SampleSet> loadSamples(const synth::Dataset& dataset, face::NetworkKind kind, const face::NetworkConfig& config,
                              SequenceFilter filter, const std::function<void(std::uint64_t, std::uint64_t)>& progress,
                              std::uint32_t stride, const std::vector<std::string>& segments) {
    VKFACE_CHECK(stride >= 1);
    SampleSet set;
    set.camera = kind == face::NetworkKind::EyeExpression ? synth::Camera::Eye : synth::Camera::Mouth;
    set.layout = dataset.layout(set.camera);
    set.channels = synth::storedChannels(set.camera);
    set.outputs = face::outputCount(kind);
    if (!dataset.has(set.camera)) {
        return makeError(fmt::format("the dataset has no {} camera frames, which the {} network is trained on",
                                     synth::cameraName(set.camera), face::kindName(kind)));
    }
    const rig::LabelTable& labels = dataset.labels(set.camera);
    if (labels.rows() != dataset.frames(set.camera)) {
        return makeError(fmt::format("the dataset's {} labels have {} rows for {} frames",
                                     synth::cameraName(set.camera), labels.rows(), dataset.frames(set.camera)));
    }
    VKFACE_ASSIGN(const std::vector<std::size_t> columns, targetColumns(labels, kind));
    const bool twoFrames = face::usesTwoFrames(kind, config);
    const bool rest = face::usesRest(kind, config);
    std::vector<std::uint64_t> frames;     // dataset frame of each sample
    std::vector<std::uint64_t> references; // with the rest reference: each sample's neutral frame
    for (const synth::Sequence& s : dataset.sequences()) {
        if (!passes(s, filter)) {
            continue;
        }
        const int c = static_cast<int>(set.camera);
        std::vector<std::uint64_t> neutral; // the sequence's frames labelled neutral, in order
        if (rest) {
            for (std::uint64_t i = s.first[c]; i < s.first[c] + s.frames[c]; ++i) {
                if (labels.neutral[i] >= 0.5f) {
                    neutral.push_back(i);
                }
            }
            if (neutral.empty()) {
                return makeError(fmt::format(
                    "a {} sequence of identity {} (frames {} to {}) has no frame labelled neutral; a neutral network "
                    "with the rest reference (--rest) learns from neutral frames of each sequence",
                    synth::cameraName(set.camera), s.identity, s.first[c], s.first[c] + s.frames[c] - 1));
            }
        }
        for (std::uint64_t i = s.first[c]; i < s.first[c] + s.frames[c]; i += stride) {
            if (segments.empty() ||
                std::find(segments.begin(), segments.end(), dataset.segmentOf(set.camera, i)) != segments.end()) {
                frames.push_back(i);
                if (rest) {
                    references.push_back(restFrameFor(neutral, i));
                }
            }
        }
    }
    if (frames.empty() && !segments.empty()) {
        return makeError(fmt::format("the dataset has no {} frames in segments of the kinds asked for ({}): its "
                                     "description may not list its script segments",
                                     synth::cameraName(set.camera), fmt::join(segments, ", ")));
    }
    if (frames.empty()) {
        return makeError(fmt::format("the dataset has no {} frames of {} sequences", synth::cameraName(set.camera),
                                     filter == SequenceFilter::HeldOut ? "held-out" : "training"));
    }
    // Each frame decoded once, whether it is a sample's frame t or another's t-k.
    std::unordered_map<std::uint64_t, std::uint32_t> slots;
    std::vector<std::uint64_t> order;
    auto slotOf = [&](std::uint64_t frame) {
        auto [it, added] = slots.emplace(frame, static_cast<std::uint32_t>(order.size()));
        if (added) {
            order.push_back(frame);
        }
        return it->second;
    };
    for (std::uint64_t frame : frames) {
        Sample sample;
        sample.frame = slotOf(frame);
        if (rest) {
            sample.previous = slotOf(references[set.samples.size()]);
        } else {
            sample.previous =
                twoFrames ? slotOf(dataset.previous(set.camera, frame, config.frameOffset)) : sample.frame;
        }
        set.samples.push_back(sample);
        if (kind == face::NetworkKind::Neutral) {
            set.targets.push_back(1.0f - labels.neutral[frame]);
        } else {
            for (std::size_t column : columns) {
                set.targets.push_back(labels.weight(frame, column));
            }
        }
    }
    const std::uint64_t bytes = set.frameBytes();
    set.pixels.resize(order.size() * bytes);
    for (std::size_t i = 0; i < order.size(); ++i) {
        VKFACE_ASSIGN(const renderer::Image image, dataset.image(set.camera, order[i]));
        if (image.pixels.size() != bytes || image.channels != set.channels) {
            return makeError(fmt::format("{}: {}x{}x{} where the dataset stores {}x{}x{}",
                                         dataset.imagePath(set.camera, order[i]).string(), image.width, image.height,
                                         image.channels, set.layout.width, set.layout.height, set.channels));
        }
        std::memcpy(set.pixels.data() + i * bytes, image.pixels.data(), bytes);
        if (progress) {
            progress(i + 1, order.size());
        }
    }
    return set;
}

Result<BatchSource> BatchSource::create(DeviceContext& device, TrainableNetwork& network, const SampleSet& set,
                                        bool augment) {
    BatchSource b;
    b.device_ = &device;
    b.network_ = &network;
    b.set_ = &set;
    const face::NetworkConfig& c = network.config();
    const std::uint32_t channels = face::inputChannels(network.kind());
    if (channels != set.channels) {
        return makeError(fmt::format("the {} network takes {} channels; the samples have {}",
                                     face::kindName(network.kind()), channels, set.channels));
    }
    for (bool large : {true, false}) {
        const ops::PreprocessConfig config{.format = channels == 3 ? ops::PixelFormat::Rgb8 : ops::PixelFormat::Gray8,
                                           .outWidth = large ? c.largeWidth : c.smallWidth,
                                           .outHeight = large ? c.largeHeight : c.smallHeight,
                                           .outChannels = channels,
                                           .antialias = true,
                                           // One pass: the batch's items then need no barriers between them.
                                           .twoPass = false};
        for (std::uint32_t copy = 0; copy < kOpCopies; ++copy) {
            VKFACE_ASSIGN(ops::Preprocess op, ops::Preprocess::create(device, config, large ? "large" : "small"));
            b.scales_.push_back(std::move(op));
        }
    }
    const synth::StoredLayout& stored = set.layout;
    for (bool large : {true, false}) {
        if (!augment) {
            break;
        }
        const ops::AugmentConfig config{
            .format = channels == 3 ? ops::PixelFormat::Rgb8 : ops::PixelFormat::Gray8,
            .frameWidth = stored.width,
            .frameHeight = stored.height,
            .field = {.x = stored.fieldX, .y = stored.fieldY, .width = stored.fieldWidth, .height = stored.fieldHeight},
            .outWidth = large ? c.largeWidth : c.smallWidth,
            .outHeight = large ? c.largeHeight : c.smallHeight,
            .maxItems = 2 * network.batch()};
        VKFACE_ASSIGN(ops::Augment op, ops::Augment::create(device, config, large ? "augment large" : "augment small"));
        b.augment_.push_back(std::move(op));
    }
    const std::uint64_t bytes = 2 * std::uint64_t(network.batch()) * set.frameBytes();
    VKFACE_ASSIGN(b.frames_, Buffer::create(device, bytes, kStorageUsage, MemoryUse::Device, "training frames"));
    b.staging_.resize(bytes);
    const synth::StoredLayout& l = set.layout;
    for (const ops::Preprocess& op : b.scales_) {
        VKFACE_TRY(op.check({.format = op.config().format,
                             .width = l.width,
                             .height = l.height,
                             .byteOffset = static_cast<std::uint32_t>(bytes - set.frameBytes())},
                            {.x = l.fieldX, .y = l.fieldY, .width = l.fieldWidth, .height = l.fieldHeight},
                            b.frames_.allocatedSize()));
    }
    return b;
}

Result<void> BatchSource::stage(std::span<const std::uint32_t> batch, std::mt19937_64* rng) {
    VKFACE_CHECK(!batch.empty() && batch.size() <= network_->batch());
    const std::uint64_t bytes = set_->frameBytes();
    targets_.clear();
    for (std::uint32_t item = 0; item < network_->batch(); ++item) {
        const Sample& s = set_->samples[batch[std::min<std::size_t>(item, batch.size() - 1)]];
        const std::uint32_t slots[] = {s.frame, s.previous};
        for (int f = 0; f < 2; ++f) {
            std::memcpy(staging_.data() + (2 * item + f) * bytes, set_->pixels.data() + slots[f] * bytes, bytes);
        }
        const std::span<const float> target = set_->target(batch[std::min<std::size_t>(item, batch.size() - 1)]);
        targets_.insert(targets_.end(), target.begin(), target.end());
    }
    VKFACE_TRY(uploadBytes(*device_, frames_, 0, std::as_bytes(std::span(staging_))));
    if (!augment_.empty()) {
        VKFACE_CHECK(rng != nullptr);
        // Frame-major items, as Augment's outputs take them: item f * n + s is frame f of sample s.
        const std::uint32_t n = network_->batch(), frames = static_cast<std::uint32_t>(network_->inputCount() / 2);
        std::vector<std::uint32_t> items;
        for (std::uint32_t f = 0; f < frames; ++f) {
            for (std::uint32_t s = 0; s < n; ++s) {
                items.push_back(2 * s + f);
            }
        }
        const std::vector<ops::AugmentParams> params = ops::drawAugment(*rng, n, frames);
        for (ops::Augment& op : augment_) {
            VKFACE_TRY(op.setItems(items, params));
        }
    }
    return network_->target().upload(targets_);
}

void BatchSource::record(Recorder& recorder) const {
    if (!augment_.empty()) {
        const std::size_t frames = network_->inputCount() / 2;
        for (std::size_t scale = 0; scale < 2; ++scale) {
            std::vector<TensorView> outputs;
            for (std::size_t f = 0; f < frames; ++f) {
                outputs.push_back(network_->input(2 * f + scale).view());
            }
            augment_[scale].record(recorder, frames_.handle(), frames_.allocatedSize(), outputs);
        }
        recorder.computeBarrier();
        return;
    }
    const synth::StoredLayout& l = set_->layout;
    const ops::Crop field{.x = l.fieldX, .y = l.fieldY, .width = l.fieldWidth, .height = l.fieldHeight};
    const std::uint64_t bytes = set_->frameBytes();
    // An op's dispatches are separated by barriers (it binds its row buffer, a placeholder in one pass, for
    // writing): kOpCopies of each scale's op make a round of that many frames between two barriers, where one op
    // would take a barrier per frame (each a wake-up of every driver thread on a CPU).
    const std::uint32_t frames = static_cast<std::uint32_t>(network_->inputCount() / 2);
    const std::uint32_t jobs = network_->batch() * frames;
    for (std::uint32_t job = 0; job < jobs; ++job) {
        const std::uint32_t item = job / frames, frame = job % frames, copy = job % kOpCopies;
        if (job > 0 && copy == 0) {
            recorder.computeBarrier();
        }
        for (std::uint32_t scale = 0; scale < 2; ++scale) {
            const ops::Preprocess& op = scales_[scale * kOpCopies + copy];
            const ops::FrameLayout layout{.format = op.config().format,
                                          .width = l.width,
                                          .height = l.height,
                                          .byteOffset = static_cast<std::uint32_t>((2 * item + frame) * bytes)};
            op.record(recorder, frames_.handle(), layout, field, ops::Normalization{},
                      network_->input(2 * frame + scale).view().items(item, 1), frames_.allocatedSize());
        }
    }
    recorder.computeBarrier();
}

Result<void> appendSamples(SampleSet& set, SampleSet&& more) {
    if (set.camera != more.camera || set.channels != more.channels || set.outputs != more.outputs ||
        set.layout.width != more.layout.width || set.layout.height != more.layout.height ||
        set.layout.fieldX != more.layout.fieldX || set.layout.fieldY != more.layout.fieldY ||
        set.layout.fieldWidth != more.layout.fieldWidth || set.layout.fieldHeight != more.layout.fieldHeight) {
        return makeError(fmt::format("the datasets' {} frames are not stored alike ({}x{}x{} and {}x{}x{}, {} and {} "
                                     "outputs); train on datasets of one camera layout",
                                     synth::cameraName(set.camera), set.layout.width, set.layout.height, set.channels,
                                     more.layout.width, more.layout.height, more.channels, set.outputs, more.outputs));
    }
    const std::uint64_t base = set.frameBytes() ? set.pixels.size() / set.frameBytes() : 0;
    const std::uint64_t added = more.frameBytes() ? more.pixels.size() / more.frameBytes() : 0;
    if (base + added > std::numeric_limits<std::uint32_t>::max()) {
        return makeError(fmt::format("{} frames in all are more than one training run holds; train on fewer datasets "
                                     "or a larger --stride",
                                     base + added));
    }
    set.pixels.insert(set.pixels.end(), more.pixels.begin(), more.pixels.end());
    set.samples.reserve(set.samples.size() + more.samples.size());
    for (const Sample& s : more.samples) {
        set.samples.push_back(
            {static_cast<std::uint32_t>(s.frame + base), static_cast<std::uint32_t>(s.previous + base)});
    }
    set.targets.insert(set.targets.end(), more.targets.begin(), more.targets.end());
    more = {};
    return {};
}

} // namespace vkface::train
