#include "align/label_transfer.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <fmt/format.h>
#include <map>
#include <optional>

namespace vkface::align {

namespace {

constexpr std::array kAudioExtensions = {".wav", ".flac", ".ogg", ".oga", ".aiff", ".aif", ".au", ".caf", ".w64"};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

Result<std::vector<std::filesystem::path>> sortedEntries(const std::filesystem::path& dir) {
    std::error_code error;
    std::vector<std::filesystem::path> entries;
    for (std::filesystem::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
        entries.push_back(it->path());
    }
    if (error) {
        return makeError(fmt::format("cannot list {}: {}", dir.string(), error.message()));
    }
    std::sort(entries.begin(), entries.end());
    return entries;
}

bool isDirectory(const std::filesystem::path& path) {
    std::error_code error;
    return std::filesystem::is_directory(path, error);
}

bool isFile(const std::filesystem::path& path) {
    std::error_code error;
    return std::filesystem::is_regular_file(path, error);
}

} // namespace

bool isAudioFile(const std::filesystem::path& path) {
    const std::string ext = lower(path.extension().string());
    return std::find(kAudioExtensions.begin(), kAudioExtensions.end(), ext) != kAudioExtensions.end();
}

Result<TransferReport> runTransfer(const TransferJob& job, const TransferSettings& settings, Aligner* aligner) {
    const auto start = std::chrono::steady_clock::now();
    std::error_code same;
    if (std::filesystem::weakly_canonical(job.outLabels, same) ==
            std::filesystem::weakly_canonical(job.referenceLabels, same) &&
        !same) {
        return makeError(fmt::format("the output {} is the reference labels file: choose another output path",
                                     job.outLabels.string()));
    }
    const auto stage = [&](std::string_view name) {
        if (settings.onStage) {
            settings.onStage(name);
        }
    };
    const auto since = [](std::chrono::steady_clock::time_point from) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
    };
    TransferReport report;
    stage("reading the audio and labels");
    VKFACE_ASSIGN(const Audio reference, readAudio(job.referenceAudio));
    VKFACE_ASSIGN(const LabelTable referenceLabels, readLabels(job.referenceLabels));
    VKFACE_ASSIGN(const Audio subject, readAudio(job.subjectAudio));
    report.readSeconds = since(start);

    std::optional<Aligner> local;
    if (aligner == nullptr) {
        AlignOptions options = settings.align;
        if (!job.plot.empty() && options.previewSize == 0) {
            options.previewSize = kPlotPreviewSize;
        }
        aligner = &local.emplace(options);
    }
    stage("aligning the audio (spectrograms, then the DTW search)");
    Result<Alignment> aligned = aligner->align(reference, subject);
    if (!aligned) {
        return std::move(aligned).error().context(
            fmt::format("aligning {} to {}", job.subjectAudio.string(), job.referenceAudio.string()));
    }
    const Alignment& alignment = aligned.value();
    stage("carrying the labels");
    auto from = std::chrono::steady_clock::now();
    Result<LabelTable> transferred = transferLabels(referenceLabels, alignment, settings.transfer);
    if (!transferred) {
        return std::move(transferred).error().context(job.referenceLabels.string());
    }

    report.transferSeconds = since(from);
    stage("writing");
    from = std::chrono::steady_clock::now();
    std::error_code error;
    if (job.outLabels.has_parent_path()) {
        std::filesystem::create_directories(job.outLabels.parent_path(), error);
        if (error) {
            return makeError(
                fmt::format("cannot create {}: {}", job.outLabels.parent_path().string(), error.message()));
        }
    }
    VKFACE_TRY(writeLabels(job.outLabels, transferred.value()));
    if (!job.plot.empty()) {
        PlotOptions plot = settings.plot;
        if (plot.title.empty()) {
            plot.title = fmt::format("{} -> {}", job.referenceAudio.filename().string(), job.subjectAudio.string());
        }
        VKFACE_TRY(writeAlignmentPlot(job.plot, alignment, &referenceLabels, &transferred.value(), plot));
    }

    report.writeSeconds = since(from);
    report.align = alignment.seconds;
    report.referenceSpeechSeconds = alignment.referenceSpeech.end - alignment.referenceSpeech.begin;
    report.subjectSpeechSeconds = alignment.subjectSpeech.end - alignment.subjectSpeech.begin;
    report.meanPathCost = alignment.dtw.normalizedCost;
    report.method = alignment.dtw.method;
    report.cells = alignment.dtw.cells;
    report.peakBytes = alignment.dtw.peakBytes;
    report.frames = transferred.value().rows();
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
}

Result<BatchPlan> planBatch(const std::filesystem::path& referenceDir, const std::filesystem::path& subjectsDir,
                            const std::filesystem::path& outDir, bool plots) {
    for (const auto& dir : {referenceDir, subjectsDir}) {
        if (!isDirectory(dir)) {
            return makeError(fmt::format("{} is not a folder", dir.string()));
        }
    }
    std::map<std::string, std::pair<std::filesystem::path, std::filesystem::path>> references;
    BatchPlan plan;
    VKFACE_ASSIGN(const std::vector<std::filesystem::path> referenceFiles, sortedEntries(referenceDir));
    for (const auto& path : referenceFiles) {
        if (!isAudioFile(path)) {
            continue;
        }
        std::filesystem::path labels = path;
        labels.replace_extension(".csv");
        if (isFile(labels)) {
            references[path.stem().string()] = {path, labels};
        } else {
            plan.skipped.push_back(fmt::format("reference/{}: no labels beside it ({})", path.filename().string(),
                                               labels.filename().string()));
        }
    }
    if (references.empty()) {
        return makeError(fmt::format("{} holds no reference sentence: expected <sentence>.wav with <sentence>.csv",
                                     referenceDir.string()));
    }
    std::size_t subjects = 0;
    VKFACE_ASSIGN(const std::vector<std::filesystem::path> subjectDirs, sortedEntries(subjectsDir));
    for (const auto& dir : subjectDirs) {
        if (!isDirectory(dir)) {
            continue;
        }
        ++subjects;
        const std::string subject = dir.filename().string();
        VKFACE_ASSIGN(const std::vector<std::filesystem::path> files, sortedEntries(dir));
        for (const auto& path : files) {
            if (!isAudioFile(path)) {
                continue;
            }
            const std::string sentence = path.stem().string();
            const auto found = references.find(sentence);
            if (found == references.end()) {
                plan.skipped.push_back(
                    fmt::format("{}/{}: no reference for sentence '{}'", subject, path.filename().string(), sentence));
                continue;
            }
            TransferJob job;
            job.subject = subject;
            job.sentence = sentence;
            job.referenceAudio = found->second.first;
            job.referenceLabels = found->second.second;
            job.subjectAudio = path;
            job.outLabels = outDir / subject / (sentence + ".csv");
            if (plots) {
                job.plot = outDir / subject / (sentence + ".png");
            }
            plan.jobs.push_back(std::move(job));
        }
    }
    if (subjects == 0) {
        return makeError(
            fmt::format("{} holds no subject folders: expected <subject>/<sentence>.wav", subjectsDir.string()));
    }
    return plan;
}

} // namespace vkface::align
