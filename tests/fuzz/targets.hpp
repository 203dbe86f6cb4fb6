// The entry points of the fuzz targets, shared by the libFuzzer programs (built with VKFACE_FUZZ) and by the
// corpus test of the normal suite (corpus_test.cpp), so a kept input is replayed through exactly the code the
// fuzzer ran. Each takes arbitrary bytes, writes them where the reader expects a file (a scratch folder of
// this process) and returns whether the input loaded. Any input must return: an abort (VKFACE_CHECK), an
// escaping exception or a sanitizer report is a finding.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

namespace vkface::fuzz {

using Bytes = std::span<const std::uint8_t>;

// A glTF avatar (.glb when the bytes start with "glTF", .gltf otherwise), then its retargeting. The bytes
// are split at the first two kPartSeparator: the model, a name-mapping JSON (none when empty), the contents
// of "b.bin" beside the model (for external buffer URIs).
bool loadGltf(Bytes data);
// A rig-weight CSV, every row read.
bool loadWeightCsv(Bytes data);
// An audio file read by align::readAudio (written as a.wav; libsndfile looks at the bytes, not the name).
bool loadAudio(Bytes data);
// A session folder replayed as `vkface replay` reads it: manifest.json is the bytes before the first
// kPartSeparator, and the parts after it are the stream files mouth, eye, imu, audio and prompts .vkrec
// (absent when there are fewer parts); every stream is then read to its end and decoded.
bool loadSession(Bytes data);
// A training dataset (synth/dataset.hpp) opened and its first frames read as training reads them. The parts
// are, in order: dataset.json, mouth/labels.csv, mouth/index.csv, mouth/000000.png, mouth/000001.png,
// eye/labels.csv, eye/index.csv, eye/000000.png and eye/gaze.csv (absent when there are fewer parts).
bool loadDataset(Bytes data);

inline constexpr char kPartSeparator[] = "\n--8<--\n";

// This process's scratch folder (created on first use, under the system's temporary folder).
const std::filesystem::path& scratchFolder();
void writeFile(const std::filesystem::path& path, Bytes data);

} // namespace vkface::fuzz
