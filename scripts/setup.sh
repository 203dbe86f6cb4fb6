#!/usr/bin/env bash
# Installs every Debian package vkface needs to build, test and run. Idempotent: when everything is
# present it checks and exits without touching apt. Run as root or with sudo available.
set -euo pipefail

packages=(
    # toolchain
    build-essential cmake ninja-build pkg-config clang clang-format libclang-rt-14-dev
    # Vulkan: headers, loader, shader compiler, SPIR-V tools, lavapipe and the Khronos validation layer
    libvulkan-dev vulkan-validationlayers mesa-vulkan-drivers libvulkan-volk-dev glslc glslang-tools spirv-tools
    # libraries
    libgtest-dev libgmock-dev libfmt-dev libcli11-dev nlohmann-json3-dev libglm-dev libglfw3-dev
    libtinygltf-dev libstb-dev libopencv-dev libopencv-dnn-dev libprotobuf-dev protobuf-compiler libonnx-dev
    libv4l-dev libhidapi-dev liblo-dev libsndfile1-dev libfftw3-dev libasound2-dev zlib1g-dev libzstd-dev
    libsamplerate0-dev libopenblas-serial-dev libespeak-ng-dev libcsv-dev # align/: resampling, GEMM, speech, CSV
    # test-time tools: speech synthesis and tempo changes for alignment tests, a virtual X server for windows,
    # an OSC receiver for the streamers
    espeak-ng sox xvfb xauth liblo-tools
    python3-torch # a reference for ONNX models (tests/engine/pytorch)
)

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        sudo="sudo"
    else
        echo "vkface setup: need root (or sudo) to install: ${missing[*]}" >&2
        exit 1
    fi
fi

echo "vkface setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "vkface setup: done"
