// Reading a dataset (dataset.hpp's Dataset): everything in its files is checked before it is used, since a
// dataset may come from anywhere (a copy cut short, another version, a hand edit): every count and size is
// checked against the description and the disk, and an Error names the file and what was wrong with it.
#include "synth/dataset.hpp"

#include "core/check.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace vkface::synth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::array<Camera, 2> kCameras = {Camera::Mouth, Camera::Eye};
// Far more frames than any dataset holds (a year at 60 fps), so sums of counts cannot overflow.
constexpr std::uint64_t kMaxFrames = std::uint64_t{1} << 31;

int slot(Camera camera) {
    return static_cast<int>(camera);
}

Result<std::string> readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(fmt::format("{} is missing or cannot be read", path.string()));
    }
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// The description's values, each checked for its type and range; errors say which key of which file.
struct Fields {
    const fs::path& file;
    std::string where; // "sequence 3", "the eye camera"

    Result<const json*> member(const json& object, const char* key) const {
        if (!object.is_object() || !object.contains(key)) {
            return makeError(fmt::format("{}: {} has no \"{}\"", file.string(), where, key));
        }
        return &object.at(key);
    }
    Result<std::uint64_t> count(const json& object, const char* key, std::uint64_t max) const {
        VKFACE_ASSIGN(const json* v, member(object, key));
        if (!v->is_number_unsigned() || v->get<std::uint64_t>() > max) {
            return makeError(fmt::format("{}: {}'s \"{}\" is {}, where a whole number in [0, {}] belongs",
                                         file.string(), where, key, v->dump(), max));
        }
        return v->get<std::uint64_t>();
    }
    Result<double> seconds(const json& object, const char* key) const {
        VKFACE_ASSIGN(const json* v, member(object, key));
        if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() < 0) {
            return makeError(fmt::format("{}: {}'s \"{}\" is {}, where a time in seconds (0 or more) belongs",
                                         file.string(), where, key, v->dump()));
        }
        return v->get<double>();
    }
    Result<bool> flag(const json& object, const char* key) const {
        VKFACE_ASSIGN(const json* v, member(object, key));
        if (!v->is_boolean()) {
            return makeError(fmt::format("{}: {}'s \"{}\" is {}, where true or false belongs", file.string(), where,
                                         key, v->dump()));
        }
        return v->get<bool>();
    }
};

Result<Sequence> sequenceFromJson(const json& j, const Fields& f) {
    Sequence s;
    VKFACE_ASSIGN(const std::uint64_t identity, f.count(j, "identity", UINT32_MAX));
    VKFACE_ASSIGN(const bool heldOut, f.flag(j, "heldOut"));
    VKFACE_ASSIGN(const std::uint64_t session, f.count(j, "session", UINT32_MAX));
    s.identity = static_cast<std::uint32_t>(identity);
    s.split = heldOut ? Split::HeldOut : Split::Training;
    s.session = static_cast<std::uint32_t>(session);
    VKFACE_ASSIGN(s.start, f.seconds(j, "start"));
    VKFACE_ASSIGN(s.duration, f.seconds(j, "duration"));
    s.about = j.value("about", json::object());
    for (Camera c : kCameras) {
        VKFACE_ASSIGN(const json* camera, f.member(j, cameraName(c)));
        const Fields inner{f.file, fmt::format("{}'s {}", f.where, cameraName(c))};
        VKFACE_ASSIGN(s.first[slot(c)], inner.count(*camera, "first", kMaxFrames));
        VKFACE_ASSIGN(s.frames[slot(c)], inner.count(*camera, "frames", kMaxFrames));
    }
    return s;
}

// A whole number field of an index or gaze row, as written (digits only).
bool parseWhole(std::string_view text, std::uint64_t& value) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc{} && end == text.data() + text.size() && !text.empty();
}
bool parseReal(std::string_view text, double& value) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc{} && end == text.data() + text.size() && !text.empty() && std::isfinite(value);
}
std::vector<std::string_view> splitFields(std::string_view line) {
    std::vector<std::string_view> fields;
    for (std::size_t start = 0;;) {
        const std::size_t comma = line.find(',', start);
        fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
        if (comma == std::string_view::npos) {
            return fields;
        }
        start = comma + 1;
    }
}

// Each line of `text` after its header, without a line ending (the file may use \r\n).
std::vector<std::string_view> bodyLines(std::string_view text, std::string_view& header) {
    std::vector<std::string_view> lines;
    std::size_t start = 0;
    bool first = true;
    while (start < text.size()) {
        std::size_t end = text.find('\n', start);
        std::string_view line =
            text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
        if (!line.empty() && line.back() == '\r') {
            line.remove_suffix(1);
        }
        (first ? header : lines.emplace_back()) = line;
        first = false;
        start = end == std::string_view::npos ? text.size() : end + 1;
    }
    return lines;
}

Result<void> checkIndex(const fs::path& dir, std::uint64_t expected, const fs::path& descriptionPath) {
    const fs::path indexPath = dir / "index.csv";
    VKFACE_ASSIGN(const std::string index, readText(indexPath));
    std::string_view header;
    const std::vector<std::string_view> lines = bodyLines(index, header);
    if (header != "frame,bytes") {
        return makeError(fmt::format("{} does not start with the header frame,bytes", indexPath.string()));
    }
    if (lines.size() != expected) {
        return makeError(fmt::format("{} lists {} frames where {} lists {}", indexPath.string(), lines.size(),
                                     descriptionPath.string(), expected));
    }
    for (std::uint64_t row = 0; row < lines.size(); ++row) {
        const std::vector<std::string_view> fields = splitFields(lines[row]);
        std::uint64_t frame = 0, bytes = 0;
        if (fields.size() != 2 || !parseWhole(fields[0], frame) || !parseWhole(fields[1], bytes) || frame != row) {
            return makeError(fmt::format("{}, line {}: '{}' is not the next frame and its size", indexPath.string(),
                                         row + 2, lines[row]));
        }
        const fs::path image = dir / frameFileName(frame);
        std::error_code ec;
        const std::uintmax_t size = fs::file_size(image, ec);
        if (ec) {
            return makeError(fmt::format("{} is missing ({}): the dataset is damaged; write it again", image.string(),
                                         ec.message()));
        }
        if (size != bytes) {
            return makeError(fmt::format("{} has {} bytes where {} says {}: the file was truncated or replaced; write "
                                         "the dataset again",
                                         image.string(), size, indexPath.string(), bytes));
        }
    }
    return {};
}

// The sequences lie end to end over each camera's frames, so every frame belongs to exactly one.
Result<void> checkSequences(const std::vector<Sequence>& sequences, Camera c, std::uint64_t frames,
                            const fs::path& descriptionPath) {
    std::uint64_t next = 0;
    for (std::size_t i = 0; i < sequences.size(); ++i) {
        if (sequences[i].first[slot(c)] != next) {
            return makeError(fmt::format("{}: sequence {}'s {} frames start at {} where the one before ends at {}",
                                         descriptionPath.string(), i, cameraName(c), sequences[i].first[slot(c)],
                                         next));
        }
        next += sequences[i].frames[slot(c)];
    }
    if (next != frames) {
        return makeError(fmt::format("{}: the sequences hold {} {} frames where the dataset has {}",
                                     descriptionPath.string(), next, cameraName(c), frames));
    }
    return {};
}

// The gaze of each eye frame (eye/gaze.csv: frame,time,yaw,pitch in degrees).
Result<std::vector<renderer::Gaze>> readGaze(const fs::path& path, std::uint64_t frames) {
    VKFACE_ASSIGN(const std::string text, readText(path));
    std::string_view header;
    const std::vector<std::string_view> lines = bodyLines(text, header);
    if (header != kGazeHeader) {
        return makeError(fmt::format("{} does not start with the header {}", path.string(), kGazeHeader));
    }
    if (lines.size() != frames) {
        return makeError(
            fmt::format("{} has {} rows where the eye camera has {} frames", path.string(), lines.size(), frames));
    }
    std::vector<renderer::Gaze> gaze;
    gaze.reserve(lines.size());
    for (std::uint64_t row = 0; row < lines.size(); ++row) {
        const std::vector<std::string_view> fields = splitFields(lines[row]);
        std::uint64_t frame = 0;
        double time = 0, yaw = 0, pitch = 0;
        if (fields.size() != 4 || !parseWhole(fields[0], frame) || frame != row || !parseReal(fields[1], time) ||
            !parseReal(fields[2], yaw) || !parseReal(fields[3], pitch) || std::abs(yaw) > 90 || std::abs(pitch) > 90) {
            return makeError(fmt::format("{}, line {}: '{}' is not the next frame, its time and a yaw and pitch in "
                                         "[-90, 90] degrees",
                                         path.string(), row + 2, lines[row]));
        }
        gaze.push_back({glm::radians(static_cast<float>(yaw)), glm::radians(static_cast<float>(pitch))});
    }
    return gaze;
}

// The width and height a PNG's header claims, so a damaged file is refused before it is decoded (a decoder
// would allocate whatever the header says).
bool pngSize(std::span<const std::uint8_t> bytes, std::uint32_t& width, std::uint32_t& height) {
    static constexpr std::uint8_t kSignature[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bytes.size() < 24 || !std::equal(std::begin(kSignature), std::end(kSignature), bytes.begin()) ||
        std::string_view(reinterpret_cast<const char*>(bytes.data()) + 12, 4) != "IHDR") {
        return false;
    }
    const auto be32 = [&](std::size_t at) {
        return std::uint32_t{bytes[at]} << 24 | std::uint32_t{bytes[at + 1]} << 16 | std::uint32_t{bytes[at + 2]} << 8 |
               std::uint32_t{bytes[at + 3]};
    };
    width = be32(16);
    height = be32(20);
    return true;
}

} // namespace

Result<Dataset> Dataset::open(const fs::path& folder) {
    Dataset d;
    d.folder_ = folder;
    const fs::path descriptionPath = folder / "dataset.json";
    if (!fs::exists(descriptionPath)) {
        return makeError(fmt::format("{} is missing: {} is not a dataset (vkface synth and vkface dataset "
                                     "from-session write them)",
                                     descriptionPath.string(), folder.string()));
    }
    VKFACE_ASSIGN(const std::string text, readText(descriptionPath));
    d.description_ = json::parse(text, nullptr, false);
    const json& description = d.description_;
    if (description.is_discarded() || !description.is_object()) {
        return makeError(fmt::format("{} is not a dataset description (not a JSON object); write the dataset again",
                                     descriptionPath.string()));
    }
    const Fields top{descriptionPath, "the description"};
    VKFACE_ASSIGN(const bool complete, top.flag(description, "complete"));
    if (!complete) {
        const json status = description.value("status", json("no reason given"));
        return makeError(fmt::format("{} says the dataset is incomplete ({}): it was cut off while being written; "
                                     "write it again",
                                     descriptionPath.string(),
                                     status.is_string() ? status.get<std::string>() : status.dump()));
    }
    VKFACE_ASSIGN(const json* sequences, top.member(description, "sequences"));
    if (!sequences->is_array()) {
        return makeError(fmt::format("{}: \"sequences\" is not a list", descriptionPath.string()));
    }
    for (std::size_t i = 0; i < sequences->size(); ++i) {
        VKFACE_ASSIGN(Sequence sequence,
                      sequenceFromJson((*sequences)[i], {descriptionPath, fmt::format("sequence {}", i)}));
        d.sequences_.push_back(std::move(sequence));
    }
    VKFACE_ASSIGN(const json* cameras, top.member(description, "cameras"));
    std::array<std::uint64_t, 2> expected{};
    std::array<bool, 2> withGaze{};
    for (Camera c : kCameras) {
        if (!cameras->is_object() || !cameras->contains(cameraName(c))) {
            VKFACE_TRY(checkSequences(d.sequences_, c, 0, descriptionPath));
            continue;
        }
        const json& cam = cameras->at(cameraName(c));
        const Fields f{descriptionPath, fmt::format("the {} camera", cameraName(c))};
        const StoredLayout l = storedLayout(c);
        VKFACE_ASSIGN(const std::uint64_t width, f.count(cam, "width", UINT32_MAX));
        VKFACE_ASSIGN(const std::uint64_t height, f.count(cam, "height", UINT32_MAX));
        if (width != l.width || height != l.height) {
            return makeError(fmt::format("{}: the {} frames are {}x{}, where this version stores {}x{}",
                                         descriptionPath.string(), cameraName(c), width, height, l.width, l.height));
        }
        VKFACE_ASSIGN(expected[slot(c)], f.count(cam, "frames", kMaxFrames));
        if (expected[slot(c)] == 0) {
            return makeError(fmt::format("{}: the {} camera has no frames", descriptionPath.string(), cameraName(c)));
        }
        VKFACE_TRY(checkSequences(d.sequences_, c, expected[slot(c)], descriptionPath));
        withGaze[slot(c)] = c == Camera::Eye && cam.contains("gaze");
        d.has_[slot(c)] = true;
    }
    if (!d.has_[0] && !d.has_[1]) {
        return makeError(fmt::format("{}: \"cameras\" names neither the mouth nor the eye camera; write the dataset "
                                     "again",
                                     descriptionPath.string()));
    }

    for (Camera c : kCameras) {
        if (!d.has_[slot(c)]) {
            continue;
        }
        const fs::path dir = folder / cameraName(c);
        VKFACE_ASSIGN(d.labels_[slot(c)], rig::readLabels(dir / "labels.csv"));
        const rig::LabelTable& labels = d.labels_[slot(c)];
        if (labels.rows() != expected[slot(c)] || labels.frames.front() != 0 ||
            labels.frames.back() != static_cast<long>(expected[slot(c)]) - 1) {
            return makeError(fmt::format("{} has {} frames ({} to {}) where {} lists {}: the labels belong to another "
                                         "dataset or were cut",
                                         (dir / "labels.csv").string(), labels.rows(), labels.frames.front(),
                                         labels.frames.back(), descriptionPath.string(), expected[slot(c)]));
        }
        VKFACE_TRY(checkIndex(dir, expected[slot(c)], descriptionPath));
        if (withGaze[slot(c)]) {
            VKFACE_ASSIGN(d.gaze_, readGaze(dir / "gaze.csv", expected[slot(c)]));
        }
    }
    return d;
}

bool Dataset::has(Camera camera) const {
    return has_[slot(camera)];
}
std::uint64_t Dataset::frames(Camera camera) const {
    return labels_[slot(camera)].rows();
}

std::optional<renderer::Gaze> Dataset::gaze(std::uint64_t eyeFrame) const {
    if (eyeFrame >= gaze_.size()) {
        return std::nullopt;
    }
    return gaze_[eyeFrame];
}

fs::path Dataset::imagePath(Camera camera, std::uint64_t index) const {
    return folder_ / cameraName(camera) / frameFileName(index);
}

Result<renderer::Image> Dataset::image(Camera camera, std::uint64_t index) const {
    VKFACE_CHECK(has(camera) && index < frames(camera));
    const fs::path path = imagePath(camera, index);
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(fmt::format("{} is missing or cannot be read", path.string()));
    }
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const StoredLayout l = storedLayout(camera);
    const std::uint32_t channels = storedChannels(camera);
    const Error damaged{fmt::format("{} is damaged: not a whole {}x{} {} PNG; write the dataset again", path.string(),
                                    l.width, l.height, channels == 3 ? "RGB" : "gray")};
    std::uint32_t width = 0, height = 0;
    if (!pngSize(bytes, width, height) || width != l.width || height != l.height) {
        return damaged;
    }
    cv::Mat decoded;
    try {
        decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
        decoded.release();
    }
    if (decoded.empty() || decoded.cols != static_cast<int>(l.width) || decoded.rows != static_cast<int>(l.height) ||
        decoded.channels() != static_cast<int>(channels) || decoded.depth() != CV_8U) {
        return damaged;
    }
    if (channels == 3) {
        cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
    }
    renderer::Image out;
    out.width = l.width;
    out.height = l.height;
    out.channels = channels;
    out.pixels.assign(decoded.data, decoded.data + decoded.total() * decoded.elemSize());
    return out;
}

const Sequence& Dataset::sequenceOf(Camera camera, std::uint64_t index) const {
    VKFACE_CHECK(!sequences_.empty());
    const auto it = std::upper_bound(sequences_.begin(), sequences_.end(), index,
                                     [&](std::uint64_t i, const Sequence& s) { return i < s.first[slot(camera)]; });
    VKFACE_CHECK(it != sequences_.begin());
    return *(it - 1);
}

std::string Dataset::segmentOf(Camera camera, std::uint64_t index) const {
    const Sequence& s = sequenceOf(camera, index);
    const rig::LabelTable& l = labels_[slot(camera)];
    const auto segments = s.about.find("segments");
    if (index >= l.times.size() || segments == s.about.end() || !segments->is_array()) {
        return {};
    }
    const double t = l.times[index] - s.start; // the performance's own clock
    for (const json& segment : *segments) {
        if (!segment.is_object()) {
            continue;
        }
        const auto start = segment.find("start"), end = segment.find("end"), kind = segment.find("kind");
        if (start == segment.end() || end == segment.end() || kind == segment.end() || !start->is_number() ||
            !end->is_number() || !kind->is_string()) {
            continue;
        }
        if (t >= start->get<double>() && t < end->get<double>()) {
            return kind->get<std::string>();
        }
    }
    return {};
}

std::uint64_t Dataset::previous(Camera camera, std::uint64_t index, std::uint64_t k) const {
    const std::uint64_t first = sequenceOf(camera, index).first[slot(camera)];
    return index - std::min(k, index - first);
}

Result<void> Dataset::verify() const {
    for (Camera c : kCameras) {
        if (!has(c)) {
            continue;
        }
        for (std::uint64_t i = 0; i < frames(c); ++i) {
            if (Result<renderer::Image> r = image(c, i); !r) {
                return std::move(r).error();
            }
        }
    }
    return {};
}

} // namespace vkface::synth
