#include "train/evaluation.hpp"

#include "engine/network.hpp"
#include "engine/recorded_commands.hpp"
#include "train/frame_inputs.hpp"
#include "train/rest_evaluation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

namespace vkface::train {

namespace {

namespace fs = std::filesystem;
using face::NetworkKind;
using synth::Camera;

constexpr VkPipelineStageFlags kAllWork = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
constexpr std::uint32_t kMouthOutputs = static_cast<std::uint32_t>(rig::kLowerFaceCount);

// The frames of the split, in dataset order; at most maxFrames of them, evenly spaced.
std::vector<std::uint64_t> framesOf(const synth::Dataset& d, Camera camera, EvalSplit split, std::uint64_t maxFrames) {
    std::vector<std::uint64_t> out;
    const int c = static_cast<int>(camera);
    for (const synth::Sequence& s : d.sequences()) {
        const bool heldOut = s.split == synth::Split::HeldOut;
        if (split == EvalSplit::All || heldOut == (split == EvalSplit::HeldOut)) {
            for (std::uint64_t i = 0; i < s.frames[c]; ++i) {
                out.push_back(s.first[c] + i);
            }
        }
    }
    if (maxFrames && out.size() > maxFrames) {
        std::vector<std::uint64_t> picked(maxFrames);
        for (std::uint64_t j = 0; j < maxFrames; ++j) {
            picked[j] = out[j * out.size() / maxFrames];
        }
        out = std::move(picked);
    }
    return out;
}

// One camera's networks on the device, all at the same batch size, recorded once: the frames' upload and
// preprocessing for each network, the networks layer by layer, and the gate where mouth and neutral both run.
struct CameraRun {
    struct Net {
        const LoadedNetwork* model = nullptr;
        std::unique_ptr<FrameInputs> inputs;
        std::unique_ptr<Network> network;
    };
    std::vector<Net> nets;
    // A neutral network with the rest reference runs apart (rest_evaluation.hpp: whole sequences, frame by
    // frame); its logits reach the gate through restLogit, uploaded batch by batch.
    const LoadedNetwork* restNeutral = nullptr;
    std::map<std::uint64_t, float> restLogits;
    Tensor restLogit;
    std::optional<ops::Gate> gate;
    Tensor gated;
    RecordedCommands commands;

    const Net* find(NetworkKind kind) const {
        for (const Net& n : nets) {
            if (n.model->kind == kind) {
                return &n;
            }
        }
        return nullptr;
    }

    Result<void> record() {
        return commands.record(0, [&](Recorder& r) -> Result<void> {
            // The last batch's reads of the frames and inputs finish before this one writes them.
            r.barrier(kAllWork, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT,
                      kAllWork, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
            std::vector<NetworkRun> runs;
            for (const Net& n : nets) {
                std::map<std::string, TensorView> views;
                for (const std::string& name : n.inputs->inputNames()) {
                    VKFACE_ASSIGN(const std::size_t i, n.network->inputIndex(name));
                    views[name] = n.network->input(i);
                }
                n.inputs->record(r, views);
                runs.push_back({n.network.get(), {}});
            }
            VKFACE_TRY(Network::recordAll(r, runs));
            r.computeBarrier();
            if (gate) {
                gate->record(r, restNeutral ? restLogit.view() : find(NetworkKind::Neutral)->network->output(0).view(),
                             find(NetworkKind::MouthExpression)->network->output(0).view(), gated.view());
            }
            r.barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                      VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                      VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT);
            return {};
        });
    }
};

Result<std::unique_ptr<CameraRun>> makeRun(DeviceContext& device, const synth::Dataset& dataset, Camera camera,
                                           const std::vector<const LoadedNetwork*>& models,
                                           const EvaluationOptions& options) {
    auto run = std::make_unique<CameraRun>();
    for (const LoadedNetwork* m : models) {
        if (face::usesRest(m->kind, m->config)) {
            run->restNeutral = m;
            continue;
        }
        CameraRun::Net n;
        n.model = m;
        Result<FrameInputs> inputs =
            FrameInputs::create(device, dataset, camera, m->kind, m->config, m->twoFrames, options.batch);
        if (!inputs) {
            return makeError(fmt::format("{}: {}", m->file, inputs.error().message));
        }
        n.inputs = std::make_unique<FrameInputs>(std::move(*inputs));
        NetworkOptions no;
        no.batch = options.batch;
        no.precision = options.precision;
        no.name = fmt::format("eval {}", face::kindName(m->kind));
        no.kernelPrefix = fmt::format("{}: ", face::kindName(m->kind));
        Result<std::unique_ptr<Network>> network = Network::create(device, m->graph, no);
        if (!network) {
            return makeError(fmt::format("{}: {}", m->file, network.error().message));
        }
        n.network = std::move(*network);
        run->nets.push_back(std::move(n));
    }
    if (run->restNeutral) {
        VKFACE_ASSIGN(run->restLogit, Tensor::create(device, {{options.batch, 1, 1, 1}}, "eval rest neutral logits"));
    }
    if (run->find(NetworkKind::MouthExpression) && (run->find(NetworkKind::Neutral) || run->restNeutral)) {
        VKFACE_ASSIGN(ops::Gate gate, ops::Gate::create(device, kMouthOutputs, "eval gate"));
        VKFACE_TRY(gate.setControls(options.gate));
        run->gate = std::move(gate);
        VKFACE_ASSIGN(run->gated, Tensor::create(device, {{options.batch, kMouthOutputs, 1, 1}}, "eval gated weights"));
    }
    VKFACE_ASSIGN(run->commands, RecordedCommands::create(device, fmt::format("eval {}", synth::cameraName(camera))));
    VKFACE_TRY(run->record());
    return run;
}

// Runs the camera's networks on `frames`, batch by batch, into `out`.
Result<void> predict(CameraRun& run, const std::vector<std::uint64_t>& frames, std::uint32_t batch,
                     CameraPredictions& out, const std::function<void(std::uint64_t)>& done) {
    const CameraRun::Net* expression = run.find(NetworkKind::MouthExpression);
    if (!expression) {
        expression = run.find(NetworkKind::EyeExpression);
    }
    const CameraRun::Net* neutral = run.find(NetworkKind::Neutral);
    out.frames = frames;
    if (expression) {
        out.outputs = face::outputCount(expression->model->kind);
        out.firstShape = expression->model->kind == NetworkKind::EyeExpression ? kMouthOutputs : 0;
    }
    for (std::size_t begin = 0; begin < frames.size(); begin += batch) {
        const std::size_t count = std::min<std::size_t>(batch, frames.size() - begin);
        const std::span<const std::uint64_t> chunk(frames.data() + begin, count);
        for (const CameraRun::Net& n : run.nets) {
            VKFACE_TRY(n.inputs->load(chunk));
        }
        std::vector<float> restLogits;
        if (run.restNeutral) {
            restLogits.assign(batch, 0.0f);
            for (std::size_t i = 0; i < count; ++i) {
                restLogits[i] = run.restLogits.at(chunk[i]);
            }
            VKFACE_TRY(run.restLogit.upload(restLogits));
            out.logits.insert(out.logits.end(), restLogits.begin(), restLogits.begin() + count);
        }
        if (!run.nets.empty()) {
            VKFACE_TRY(run.commands.submitAndWait(0));
        }
        if (expression) {
            VKFACE_ASSIGN(const std::vector<float> values, expression->network->output(0).download());
            out.expression.insert(out.expression.end(), values.begin(), values.begin() + count * out.outputs);
        }
        if (neutral) {
            VKFACE_ASSIGN(const std::vector<float> values, neutral->network->output(0).download());
            out.logits.insert(out.logits.end(), values.begin(), values.begin() + count);
        }
        if (run.gate) {
            VKFACE_ASSIGN(const std::vector<float> values, run.gated.download());
            out.gated.insert(out.gated.end(), values.begin(), values.begin() + count * kMouthOutputs);
        }
        done(count);
    }
    return {};
}

void countRange(RangeCount& r, std::span<const float> values) {
    for (float v : values) {
        if (r.values == 0) {
            r.min = r.max = v;
        }
        r.min = std::min<double>(r.min, v);
        r.max = std::max<double>(r.max, v);
        ++r.values;
        r.outside += !(v >= 0.0f && v <= 1.0f);
    }
}

// The labels of every frame, all 57 weights in rig order.
std::vector<float> truths(const synth::Dataset& d, Camera camera, const std::vector<std::uint64_t>& frames) {
    std::vector<float> out;
    out.reserve(frames.size() * rig::kShapeCount);
    for (std::uint64_t f : frames) {
        const std::vector<float> w = d.labels(camera).rigWeights(f);
        out.insert(out.end(), w.begin(), w.end());
    }
    return out;
}

ExpressionReport expressionReport(const LoadedNetwork& model, const CameraPredictions& p,
                                  const std::vector<float>& truth, const synth::Dataset& dataset, Camera camera) {
    ExpressionReport r;
    r.kind = model.kind;
    r.file = model.file;
    r.frames = p.frames.size();
    const bool gated = !p.gated.empty();
    std::vector<double> sum(p.outputs), clampedSum(p.outputs), gatedSum(p.outputs), worst(p.outputs), rest(p.outputs);
    for (std::size_t f = 0; f < p.frames.size(); ++f) {
        std::string kind = dataset.segmentOf(camera, p.frames[f]);
        SegmentError& segment = r.segments[kind.empty() ? "unlabelled" : kind];
        ++segment.frames;
        for (std::uint32_t s = 0; s < p.outputs; ++s) {
            const double t = truth[f * rig::kShapeCount + p.firstShape + s];
            segment.maeClamped += std::abs(std::clamp(p.expression[f * p.outputs + s], 0.0f, 1.0f) - t);
            segment.atRest += std::abs(t);
            const float v = p.expression[f * p.outputs + s];
            const double e = std::abs(v - t);
            sum[s] += e;
            rest[s] += std::abs(t);
            clampedSum[s] += std::abs(std::clamp(v, 0.0f, 1.0f) - t);
            worst[s] = std::max(worst[s], e);
            if (gated) {
                gatedSum[s] += std::abs(p.gated[f * p.outputs + s] - t);
            }
        }
    }
    const double n = static_cast<double>(std::max<std::size_t>(p.frames.size(), 1));
    {
        double squaredError = 0, squaredDeviation = 0;
        for (std::uint32_t s = 0; s < p.outputs; ++s) {
            double mean = 0;
            for (std::size_t f = 0; f < p.frames.size(); ++f) {
                mean += truth[f * rig::kShapeCount + p.firstShape + s];
            }
            mean /= n;
            for (std::size_t f = 0; f < p.frames.size(); ++f) {
                const double t = truth[f * rig::kShapeCount + p.firstShape + s];
                const double v = std::clamp(p.expression[f * p.outputs + s], 0.0f, 1.0f);
                squaredError += (v - t) * (v - t);
                squaredDeviation += (t - mean) * (t - mean);
            }
        }
        r.explained = squaredDeviation > 0 ? 1 - squaredError / squaredDeviation : 0;
    }
    std::map<rig::Group, GroupError> groups;
    for (std::uint32_t s = 0; s < p.outputs; ++s) {
        const rig::Blendshape& b = rig::shapes()[p.firstShape + s];
        ShapeError e{std::string(b.name), b.group, sum[s] / n, worst[s], std::nullopt};
        GroupError& g = groups.try_emplace(b.group, GroupError{b.group, 0, 0, 0, 0, std::nullopt}).first->second;
        g.mae += e.mae;
        g.maeClamped += clampedSum[s] / n;
        g.atRest += rest[s] / n;
        r.maeClamped += clampedSum[s] / n;
        r.atRest += rest[s] / n;
        if (gated) {
            e.gatedMae = gatedSum[s] / n;
            g.gatedMae = g.gatedMae.value_or(0) + *e.gatedMae;
        }
        ++g.shapes;
        r.mae += e.mae;
        r.shapes.push_back(std::move(e));
    }
    for (auto& [group, g] : groups) {
        g.mae /= static_cast<double>(g.shapes);
        g.maeClamped /= static_cast<double>(g.shapes);
        g.atRest /= static_cast<double>(g.shapes);
        if (g.gatedMae) {
            *g.gatedMae /= static_cast<double>(g.shapes);
        }
        r.groups.push_back(g);
    }
    r.mae /= static_cast<double>(std::max<std::uint32_t>(p.outputs, 1));
    r.maeClamped /= static_cast<double>(std::max<std::uint32_t>(p.outputs, 1));
    r.atRest /= static_cast<double>(std::max<std::uint32_t>(p.outputs, 1));
    for (auto& [kind, segment] : r.segments) {
        const double values = static_cast<double>(segment.frames) * std::max<std::uint32_t>(p.outputs, 1);
        segment.maeClamped /= values;
        segment.atRest /= values;
    }
    countRange(r.range, p.expression);
    return r;
}

bool labelledNeutral(const synth::Dataset& d, std::uint64_t frame) {
    return d.labels(Camera::Mouth).neutral[frame] >= 0.5f;
}

// The strongest of a row's lower-face weights: what synth compares with Performance::kNeutralThreshold.
float strongestLowerFace(const rig::LabelTable& labels, std::uint64_t row) {
    float strongest = 0;
    for (std::size_t c = 0; c < labels.shapes.size(); ++c) {
        if (labels.shapes[c] < rig::kLowerFaceCount) {
            strongest = std::max(strongest, labels.weight(row, c));
        }
    }
    return strongest;
}

NeutralReport neutralReport(const LoadedNetwork& model, const synth::Dataset& d, const CameraPredictions& p) {
    NeutralReport r;
    r.file = model.file;
    r.frames = p.frames.size();
    for (std::size_t f = 0; f < p.frames.size(); ++f) {
        const bool expressive = !labelledNeutral(d, p.frames[f]);
        const bool predicted = p.logits[f] > 0;
        r.expressiveFrames += expressive;
        r.truePositives += expressive && predicted;
        r.trueNegatives += !expressive && !predicted;
        if (expressive) {
            const float strength = strongestLowerFace(d.labels(Camera::Mouth), p.frames[f]);
            for (std::size_t b = 0; b + 1 < NeutralReport::kStrengthBands.size(); ++b) {
                if (strength < NeutralReport::kStrengthBands[b + 1]) {
                    ++r.bandFrames[b];
                    r.bandRecognised[b] += predicted;
                    break;
                }
            }
        }
    }
    return r;
}

GateReport gateReport(const synth::Dataset& d, const CameraPredictions& p, const std::vector<float>& truth,
                      ops::GateControls controls) {
    GateReport r;
    r.controls = controls;
    for (std::size_t f = 0; f < p.frames.size(); ++f) {
        double ungated = 0, gated = 0;
        for (std::uint32_t s = 0; s < kMouthOutputs; ++s) {
            const double t = truth[f * rig::kShapeCount + s];
            ungated += std::abs(p.expression[f * kMouthOutputs + s] - t);
            gated += std::abs(p.gated[f * kMouthOutputs + s] - t);
        }
        for (GatedError* e : {labelledNeutral(d, p.frames[f]) ? &r.neutralFrames : &r.expressiveFrames, &r.allFrames}) {
            ++e->frames;
            e->ungated += ungated / kMouthOutputs;
            e->gated += gated / kMouthOutputs;
        }
    }
    for (GatedError* e : {&r.neutralFrames, &r.expressiveFrames, &r.allFrames}) {
        if (e->frames) {
            e->ungated /= static_cast<double>(e->frames);
            e->gated /= static_cast<double>(e->frames);
        }
    }
    countRange(r.range, p.gated);
    return r;
}

} // namespace

const char* evalSplitName(EvalSplit split) {
    switch (split) {
    case EvalSplit::HeldOut:
        return "held-out";
    case EvalSplit::Training:
        return "training";
    case EvalSplit::All:
        return "all";
    }
    return "?";
}

Result<EvalSplit> evalSplitByName(std::string_view name) {
    for (EvalSplit s : {EvalSplit::HeldOut, EvalSplit::Training, EvalSplit::All}) {
        if (name == evalSplitName(s)) {
            return s;
        }
    }
    return makeError(fmt::format("unknown split '{}'; use held-out, training or all", name));
}

bool Evaluation::weightsInRange() const {
    return (!mouth || mouth->range.allInside()) && (!eye || eye->range.allInside()) &&
           (!gate || gate->range.allInside());
}

Result<Evaluation> evaluate(DeviceContext& device, const ModelSet& models, const synth::Dataset& dataset,
                            const fs::path& datasetPath, const EvaluationOptions& options) {
    if (options.batch == 0) {
        return makeError("the evaluation's batch size must be at least 1");
    }
    Evaluation ev;
    ev.model = models.source;
    ev.dataset = datasetPath.string();
    ev.split = options.split;
    std::map<Camera, std::vector<const LoadedNetwork*>> byCamera;
    for (const LoadedNetwork& n : models.networks) {
        const Camera camera = n.kind == NetworkKind::EyeExpression ? Camera::Eye : Camera::Mouth;
        if (!dataset.has(camera)) {
            return makeError(fmt::format("the dataset {} has no {} camera frames, which the {} network ({}) reads; "
                                         "evaluate it on a dataset made with that camera",
                                         datasetPath.string(), synth::cameraName(camera), face::kindName(n.kind),
                                         n.file));
        }
        byCamera[camera].push_back(&n);
    }
    std::map<Camera, std::vector<std::uint64_t>> frames;
    std::uint64_t total = 0;
    for (const auto& [camera, nets] : byCamera) {
        frames[camera] = framesOf(dataset, camera, options.split, options.maxFrames);
        if (frames[camera].empty()) {
            return makeError(fmt::format("the dataset {} has no {} frames of the {} camera; choose another --split",
                                         datasetPath.string(), evalSplitName(options.split),
                                         synth::cameraName(camera)));
        }
        total += frames[camera].size();
        for (const LoadedNetwork* n : nets) {
            if (face::usesRest(n->kind, n->config)) {
                total += restFrames(dataset, frames[camera]);
            }
        }
    }
    std::uint64_t done = 0;
    if (options.progress) {
        options.progress(0, total);
    }
    for (const auto& [camera, nets] : byCamera) {
        VKFACE_ASSIGN(std::unique_ptr<CameraRun> run, makeRun(device, dataset, camera, nets, options));
        CameraPredictions& p = camera == Camera::Mouth ? ev.mouthFrames : ev.eyeFrames;
        if (run->restNeutral) {
            VKFACE_ASSIGN(run->restLogits, restLogits(device, dataset, *run->restNeutral, frames[camera], options.batch,
                                                      options.rest, [&](std::uint64_t n) {
                                                          done += n;
                                                          if (options.progress) {
                                                              options.progress(done, total);
                                                          }
                                                      }));
        }
        VKFACE_TRY(predict(*run, frames[camera], options.batch, p, [&](std::uint64_t n) {
            done += n;
            if (options.progress) {
                options.progress(done, total);
            }
        }));
        const std::vector<float> truth = truths(dataset, camera, p.frames);
        if (const CameraRun::Net* n = run->find(NetworkKind::MouthExpression)) {
            ev.mouth = expressionReport(*n->model, p, truth, dataset, camera);
        }
        if (const CameraRun::Net* n = run->find(NetworkKind::EyeExpression)) {
            ev.eye = expressionReport(*n->model, p, truth, dataset, camera);
        }
        if (const CameraRun::Net* n = run->find(NetworkKind::Neutral)) {
            ev.neutral = neutralReport(*n->model, dataset, p);
        } else if (run->restNeutral) {
            ev.neutral = neutralReport(*run->restNeutral, dataset, p);
        }
        if (run->gate) {
            ev.gate = gateReport(dataset, p, truth, options.gate);
        }
    }
    return ev;
}

} // namespace vkface::train
