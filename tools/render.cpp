// vkface render: renders an avatar with rig weights from a CSV file, a stream on stdin, or the command line,
// from one of the camera presets, to a PNG, a numbered PNG sequence or a video file, headless.
#include "tools/commands.hpp"

#include "core/files.hpp"
#include "tools/lib/progress.hpp"
#include "tools/options.hpp"

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"
#include "rig/labels.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace vkface::tools {

namespace {

using namespace vkface::renderer;

struct RenderOptions {
    std::string avatar = "reference";
    std::string mapping;
    int appearanceSeed = -1;
    std::string weights;
    std::vector<std::string> shapes;  // NAME=W, rig shapes
    std::vector<std::string> targets; // NAME=W, the avatar's own targets
    std::string view = "front";
    std::string eye = "left";
    int width = 0, height = 0;
    std::string pose;
    float room = 1.0f, leds = 1.0f;
    int slippageSeed = -1;
    float slippageScale = 1.0f;
    std::string output;
    double fps = 30.0;
    bool listShapes = false, listTargets = false;
};

Result<std::pair<std::string, float>> parseAssignment(const std::string& text) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
        return makeError(fmt::format("'{}' is not NAME=WEIGHT", text));
    }
    const std::string value = text.substr(eq + 1);
    char* end = nullptr;
    const float w = std::strtof(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size()) {
        return makeError(fmt::format("'{}': '{}' is not a number", text, value));
    }
    if (!(w >= 0.0f && w <= 1.0f)) {
        return makeError(fmt::format("'{}': a weight must be within [0, 1]", text));
    }
    return std::pair{text.substr(0, eq), w};
}

void listShapes() {
    for (const rig::Blendshape& s : rig::shapes()) {
        fmt::print("{:<20} {:<11} {}\n", s.name, rig::groupName(s.group), s.description);
    }
}

void listTargets(const Avatar& avatar) {
    const RetargetMatrix& m = avatar.rig.matrix;
    for (std::uint32_t t = 0; t < m.targetCount(); ++t) {
        std::string drivers;
        for (std::uint32_t k = m.rowStart[t]; k < m.rowStart[t + 1]; ++k) {
            drivers +=
                fmt::format("{}{}×{}", drivers.empty() ? "" : " + ", m.value[k], rig::shapes()[m.column[k]].name);
        }
        fmt::print("{:<28} {}\n", avatar.mesh.targets[t].name, drivers.empty() ? "(not driven)" : drivers);
    }
}

// Where frame i goes: one PNG, a printf-style numbered PNG sequence, or a video. Nothing replaces what is at
// the target until every frame is rendered: a video is written beside it and moved into place (VideoWriter), a
// single PNG is kept until the input has ended (a second frame is an error, with the old file untouched), and a
// sequence goes to a temporary folder beside it whose frames are moved into place at the end.
class Output {
public:
    static Result<Output> open(const std::string& path, std::uint32_t width, std::uint32_t height, double fps) {
        Output out;
        out.path_ = path;
        const std::string ext = std::filesystem::path(path).extension().string();
        if (ext == ".avi" || ext == ".mkv" || ext == ".mp4") {
            VKFACE_ASSIGN(VideoWriter video, VideoWriter::open(path, width, height, fps));
            out.video_ = std::make_unique<VideoWriter>(std::move(video));
        } else if (ext != ".png") {
            return makeError(fmt::format("cannot write '{}': the output must end in .png (a %05d in the name makes "
                                         "a sequence), .avi, .mkv or .mp4",
                                         path));
        }
        out.sequence_ = path.find('%') != std::string::npos;
        if (out.sequence_) {
            const std::size_t at = path.find('%');
            const std::size_t d = path.find('d', at);
            if (d == std::string::npos) {
                return makeError(fmt::format("'{}': the sequence pattern needs a %d (e.g. frame_%05d.png)", path));
            }
            const std::string spec = path.substr(at + 1, d - at - 1);
            out.digits_ = spec.empty() ? 0 : std::atoi(spec.c_str());
            out.prefix_ = path.substr(0, at);
            out.suffix_ = path.substr(d + 1);
            const std::filesystem::path first(out.frameName(0));
            out.staging_ = temporaryFileFor(first.parent_path() / "sequence");
            std::error_code ec;
            std::filesystem::create_directory(out.staging_, ec);
            if (ec) {
                return makeError(fmt::format("cannot write the sequence {}: {}", path, ec.message()));
            }
        }
        return out;
    }

    Output() = default;
    Output(Output&&) noexcept = default;
    Output& operator=(Output&&) noexcept = default;
    ~Output() {
        if (!staging_.empty()) {
            std::error_code ec;
            std::filesystem::remove_all(staging_, ec);
        }
    }

    Result<void> write(const Image& image, std::size_t index) {
        if (video_) {
            return video_->write(image);
        }
        if (!sequence_) {
            if (index > 0) {
                return makeError(fmt::format("{} frames to write but one output file '{}' (left as it was); put "
                                             "%05d in the name for a numbered sequence, or write a video",
                                             index + 1, path_));
            }
            single_ = image;
            return {};
        }
        const std::filesystem::path name(frameName(index));
        VKFACE_TRY(writePng(staging_ / name.filename(), image));
        staged_.push_back(name);
        return {};
    }

    // Puts the frames in place; an Error when there were none.
    Result<void> close(std::size_t frames) {
        if (frames == 0) {
            return makeError(fmt::format("no frames to render (the weights have no rows); {} was not written", path_));
        }
        if (video_) {
            return video_->close();
        }
        if (!sequence_) {
            return writePng(path_, single_);
        }
        for (const std::filesystem::path& name : staged_) {
            std::error_code ec;
            std::filesystem::rename(staging_ / name.filename(), name, ec);
            if (ec) {
                return makeError(fmt::format("cannot move the frame {} into place: {}", name.string(), ec.message()));
            }
        }
        return {};
    }

private:
    std::string frameName(std::size_t index) const { return prefix_ + fmt::format("{:0{}}", index, digits_) + suffix_; }

    std::string path_;
    bool sequence_ = false;
    int digits_ = 0;
    std::string prefix_, suffix_;
    std::filesystem::path staging_;
    std::vector<std::filesystem::path> staged_;
    Image single_;
    std::unique_ptr<VideoWriter> video_;
};

Result<void> runRender(const RenderOptions& o, const GlobalOptions& global) {
    if (o.listShapes) {
        listShapes();
        return {};
    }
    AvatarOptions avatarOptions;
    avatarOptions.mappingFile = o.mapping;
    if (o.appearanceSeed >= 0) {
        avatarOptions.appearance = Appearance::random(static_cast<std::uint32_t>(o.appearanceSeed));
    }
    VKFACE_ASSIGN(Avatar avatar, loadAvatar(o.avatar, avatarOptions));
    for (const std::string& w : avatar.warnings) {
        fmt::print(stderr, "vkface: warning: {}\n", w);
    }
    if (o.listTargets) {
        listTargets(avatar);
        return {};
    }
    const bool ownTargets = !o.targets.empty();
    if (!ownTargets && !avatar.rig.report.missingWarning().empty()) {
        fmt::print(stderr, "vkface: warning: {}\n", avatar.rig.report.missingWarning());
    }
    if (o.output.empty()) {
        return makeError("no output: give -o image.png, frames_%05d.png or video.avi/.mkv/.mp4");
    }

    ViewSpec view;
    VKFACE_ASSIGN(view.kind, parseViewKind(o.view));
    if (o.eye != "left" && o.eye != "right") {
        return makeError(fmt::format("--eye must be left or right, not '{}'", o.eye));
    }
    view.eye = o.eye == "left" ? EyeSide::Left : EyeSide::Right;
    if (!o.pose.empty()) {
        VKFACE_ASSIGN(view.pose.rotation, parseQuaternion(o.pose));
    }
    view.lighting = {o.room, o.leds};
    if (o.slippageSeed >= 0) {
        view.slippage = Slippage::random(static_cast<std::uint32_t>(o.slippageSeed), o.slippageScale);
    }
    const ViewDefaults defaults = viewDefaults(view.kind);
    const std::uint32_t width = o.width > 0 ? std::uint32_t(o.width) : defaults.width;
    const std::uint32_t height = o.height > 0 ? std::uint32_t(o.height) : defaults.height;

    // The weights of every frame: one from --shape/--target, or a CSV stream.
    std::vector<float> fixed(ownTargets ? avatar.mesh.targets.size() : rig::kShapeCount, 0.0f);
    for (const std::string& a : ownTargets ? o.targets : o.shapes) {
        VKFACE_ASSIGN(auto assignment, parseAssignment(a));
        const std::optional<std::size_t> index =
            ownTargets ? avatar.mesh.targetIndex(assignment.first) : rig::indexOf(assignment.first);
        if (!index) {
            return makeError(fmt::format("'{}' is not {} (see --{})", assignment.first,
                                         ownTargets ? "a target of this avatar" : "a rig shape",
                                         ownTargets ? "list-targets" : "list-shapes"));
        }
        fixed[*index] = assignment.second;
    }
    std::ifstream file;
    std::optional<rig::LabelReader> reader;
    if (!o.weights.empty()) {
        if (ownTargets || !o.shapes.empty()) {
            return makeError("--weights cannot be combined with --shape or --target");
        }
        std::istream* in = &std::cin;
        if (o.weights != "-") {
            file.open(o.weights);
            if (!file) {
                return makeError(fmt::format("cannot open the weights file {}", o.weights));
            }
            in = &file;
        }
        VKFACE_ASSIGN(reader, rig::LabelReader::open(*in, o.weights == "-" ? "stdin" : o.weights));
    }

    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    const RetargetMatrix matrix =
        ownTargets ? identityRetarget(static_cast<std::uint32_t>(avatar.mesh.targets.size())) : avatar.rig.matrix;
    VKFACE_ASSIGN(GpuAvatar gpu, GpuAvatar::create(*device, avatar.mesh, matrix));
    VKFACE_ASSIGN(OffscreenRenderer renderer, OffscreenRenderer::create(*device, gpu, width, height));
    VKFACE_ASSIGN(Output output, Output::open(o.output, width, height, o.fps));
    const FrameSetup setup = frameSetup(view, avatar.mesh, width, height);

    std::size_t frames = 0;
    Progress progress("rendering", 0, "frames"); // a stream of rows: the total is not known
    while (true) {
        if (reader) {
            VKFACE_ASSIGN(std::optional<rig::LabelRow> frame, reader->next());
            if (!frame) {
                break;
            }
            renderer.setWeights(reader->rigWeights(*frame));
        } else {
            if (frames == 1) {
                break;
            }
            renderer.setWeights(fixed);
        }
        VKFACE_ASSIGN(Image image, renderer.render(setup));
        VKFACE_TRY(output.write(image, frames));
        ++frames;
        progress.update(frames);
    }
    progress.finish();
    VKFACE_TRY(output.close(frames));
    fmt::print("rendered {} frame{} of {} ({} view, {}×{}) to {}\n", frames, frames == 1 ? "" : "s", avatar.mesh.name,
               viewKindName(view.kind), width, height, o.output);
    return {};
}

void setupRender(CLI::App& cmd, GlobalOptions& global) {
    static RenderOptions o;
    cmd.description("Render an avatar with rig weights to an image, an image sequence or a video (headless)");
    cmd.add_option("--avatar", o.avatar, "'reference' (the procedural head) or a .gltf/.glb file")
        ->capture_default_str();
    cmd.add_option("--mapping", o.mapping, "JSON file mapping a glTF avatar's target names to rig shapes");
    cmd.add_option("--appearance-seed", o.appearanceSeed, "random appearance of the reference head (seed)")
        ->check(countIn(0, 2147483647));
    cmd.add_option("--weights", o.weights, "CSV of rig weights, frame,time,<shapes...>,neutral ('-' reads stdin)");
    cmd.add_option("--shape", o.shapes, "rig shape weight for a single frame, NAME=W (repeatable)");
    cmd.add_option("--target", o.targets, "the avatar's own target weight, NAME=W (repeatable; no retargeting)");
    cmd.add_option("--view", o.view, "front, mouth (headset mouth camera) or eye (infrared eye camera)")
        ->capture_default_str();
    cmd.add_option("--eye", o.eye, "which eye the eye camera watches: left or right")->capture_default_str();
    cmd.add_option("--width", o.width, "image width (default: the view's, 640 or 320)")->check(countIn(1, 8192));
    cmd.add_option("--height", o.height, "image height (default: the view's, 480 or 240)")->check(countIn(1, 8192));
    cmd.add_option("--pose", o.pose, "head rotation as a quaternion w,x,y,z");
    cmd.add_option("--room", o.room, "room light, 1 bright … 0 dark (LEDs only)")
        ->capture_default_str()
        ->check(finiteIn(0, 1));
    cmd.add_option("--leds", o.leds, "headset LED intensity (1 as built, 0 off)")
        ->capture_default_str()
        ->check(finiteIn(0, 10));
    cmd.add_option("--slippage", o.slippageSeed, "headset slippage: a random small offset from this seed")
        ->check(countIn(0, 2147483647));
    cmd.add_option("--slippage-scale", o.slippageScale, "scale of the slippage (1: ±2.5°, ±3 mm)")
        ->check(finiteIn(0, 10));
    cmd.add_option("-o,--out", o.output, "out.png, frames_%05d.png, or out.avi/.mkv/.mp4")->check(outputPath());
    cmd.add_option("--output", o.output)
        ->group("")
        ->check(outputPath()); // the spelling before -o/--out, kept for old scripts
    cmd.add_option("--fps", o.fps, "video frame rate")->capture_default_str()->check(finiteIn(1, 1000));
    cmd.add_flag("--list-shapes", o.listShapes, "list the rig's shapes and exit");
    cmd.add_flag("--list-targets", o.listTargets, "list the avatar's targets and what drives them, and exit");
    cmd.callback([&global] {
        if (Result<void> r = runRender(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(render, setupRender);

} // namespace vkface::tools
