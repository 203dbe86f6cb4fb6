#include "train/checkpoint.hpp"

#include "core/files.hpp"
#include "engine/onnx.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>
#include <iterator>

namespace vkface::train {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'V', 'K', 'F', 'T', 'R', 'A', 'I', 'N'};
constexpr std::uint32_t kVersion = 1;

std::uint64_t fnv1a(std::span<const std::byte> bytes) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::byte b : bytes) {
        h = (h ^ std::to_integer<std::uint64_t>(b)) * 0x100000001b3ull;
    }
    return h;
}

template <typename T>
void append(std::vector<std::byte>& out, const T& value) {
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    out.insert(out.end(), p, p + sizeof(T));
}

Result<std::vector<std::byte>> readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(fmt::format("{}: cannot be read ({})", path.string(),
                                     fs::exists(path) ? "permission or I/O error" : "no such file"));
    }
    std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::byte> bytes(chars.size());
    std::memcpy(bytes.data(), chars.data(), chars.size());
    return bytes;
}

std::string modelFileName(std::uint32_t epoch) {
    return fmt::format("model-epoch{:04}.onnx", epoch);
}

} // namespace

Result<void> writeCheckpoint(const fs::path& folder, const graph::Graph& model, const TrainingState& state) {
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) {
        return makeError(fmt::format("{}: cannot create the checkpoint folder: {}", folder.string(), ec.message()));
    }
    VKFACE_ASSIGN(const std::vector<std::byte> onnx, exportOnnx(model));
    const std::string modelName = modelFileName(state.epochsDone);
    VKFACE_TRY(replaceFile(folder / modelName, onnx));

    const nlohmann::json header = {{"network", face::kindName(state.kind)},
                                   {"epochs_done", state.epochsDone},
                                   {"epochs", state.epochs},
                                   {"step", state.step},
                                   {"steps_per_epoch", state.stepsPerEpoch},
                                   {"seed", state.seed},
                                   {"rng", state.rng},
                                   {"accumulators", state.accumulators.size()},
                                   {"model", {{"file", modelName}, {"bytes", onnx.size()}, {"fnv1a", fnv1a(onnx)}}}};
    const std::string text = header.dump();
    std::vector<std::byte> bytes;
    bytes.insert(bytes.end(), reinterpret_cast<const std::byte*>(kMagic),
                 reinterpret_cast<const std::byte*>(kMagic) + sizeof(kMagic));
    append(bytes, kVersion);
    append(bytes, std::uint64_t(text.size()));
    bytes.insert(bytes.end(), reinterpret_cast<const std::byte*>(text.data()),
                 reinterpret_cast<const std::byte*>(text.data()) + text.size());
    const auto floats = std::as_bytes(std::span(state.accumulators));
    bytes.insert(bytes.end(), floats.begin(), floats.end());
    append(bytes, fnv1a(bytes));
    VKFACE_TRY(replaceFile(folder / "state.bin", bytes));
    // Only now are the older epochs' models no longer named by the state.
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        if (name != modelName && name.starts_with("model-epoch") && name.ends_with(".onnx")) {
            fs::remove(entry.path(), ec);
        }
    }
    return {};
}

Result<Checkpoint> readCheckpoint(const fs::path& folder) {
    const fs::path statePath = folder / "state.bin";
    VKFACE_ASSIGN(const std::vector<std::byte> bytes, readBytes(statePath));
    const std::string what = statePath.string();
    constexpr std::size_t kHead = sizeof(kMagic) + 4 + 8;
    if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
        return makeError(fmt::format("{}: not a vkface training checkpoint (it does not start with {}); give --resume "
                                     "a folder that vkface train wrote with --checkpoint",
                                     what, std::string(kMagic, sizeof(kMagic))));
    }
    if (bytes.size() < kHead + 8) {
        return makeError(fmt::format("{}: cut short ({} bytes); the checkpoint cannot be used", what, bytes.size()));
    }
    std::uint32_t version = 0;
    std::uint64_t length = 0, stored = 0;
    std::memcpy(&version, bytes.data() + sizeof(kMagic), 4);
    std::memcpy(&length, bytes.data() + sizeof(kMagic) + 4, 8);
    if (version != kVersion) {
        return makeError(
            fmt::format("{}: checkpoint version {}, where this vkface reads version {}", what, version, kVersion));
    }
    std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
    if (length > bytes.size() - kHead - 8 || fnv1a(std::span(bytes).first(bytes.size() - 8)) != stored) {
        return makeError(fmt::format("{}: truncated or damaged (its checksum does not match); the checkpoint cannot "
                                     "be used: resume from another, or train from the start",
                                     what));
    }
    Checkpoint c;
    try {
        const nlohmann::json j =
            nlohmann::json::parse(std::string(reinterpret_cast<const char*>(bytes.data() + kHead), length));
        TrainingState& s = c.state;
        VKFACE_ASSIGN(s.kind, face::kindByName(j.at("network").get<std::string>()));
        s.epochsDone = j.at("epochs_done").get<std::uint32_t>();
        s.epochs = j.at("epochs").get<std::uint32_t>();
        s.step = j.at("step").get<std::uint64_t>();
        s.stepsPerEpoch = j.at("steps_per_epoch").get<std::uint64_t>();
        s.seed = j.at("seed").get<std::uint32_t>();
        s.rng = j.at("rng").get<std::string>();
        const std::uint64_t count = j.at("accumulators").get<std::uint64_t>();
        if (count * 4 != bytes.size() - kHead - length - 8) {
            return makeError(fmt::format("{}: says {} accumulators but holds {} bytes of them", what, count,
                                         bytes.size() - kHead - length - 8));
        }
        s.accumulators.resize(count);
        std::memcpy(s.accumulators.data(), bytes.data() + kHead + length, count * 4);
        const nlohmann::json& m = j.at("model");
        c.modelFile = folder / m.at("file").get<std::string>();
        VKFACE_ASSIGN(const std::vector<std::byte> onnx, readBytes(c.modelFile));
        if (onnx.size() != m.at("bytes").get<std::uint64_t>() || fnv1a(onnx) != m.at("fnv1a").get<std::uint64_t>()) {
            return makeError(fmt::format("{}: not the model {} names (another size or contents): the checkpoint is "
                                         "damaged",
                                         c.modelFile.string(), what));
        }
        VKFACE_ASSIGN(c.model, importOnnx(onnx));
    } catch (const nlohmann::json::exception& e) {
        return makeError(fmt::format("{}: its description is not valid: {}", what, e.what()));
    }
    return c;
}

} // namespace vkface::train
