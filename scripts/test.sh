#!/usr/bin/env bash
# Sets up a fresh machine (Debian packages), builds vkface and runs the whole test suite on the Vulkan device
# (lavapipe where there is no GPU) with the validation layer on. The last line is ctest's summary.
#   scripts/test.sh          the default build
#   scripts/test.sh --asan   also run the suite under AddressSanitizer + UBSan first (CI does; one process
#                            per gtest suite there, docs/DEVELOPING.md)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

jobs=$(nproc)
if [ "${1:-}" = "--asan" ] || [ "${CI:-}" = "true" ]; then
    cmake --preset asan >/dev/null
    # Only the test programs (and what they link): the default build below makes the vkface program too.
    cmake --build --preset asan -j "$jobs" --target vkface_tests
    ctest --preset asan --label-exclude 'slow|style'
fi
cmake --preset default >/dev/null
cmake --build --preset default -j "$jobs"
ctest --preset default
