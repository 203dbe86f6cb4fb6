#!/usr/bin/env bash
# Sets up a fresh machine (Debian packages), builds vkface and runs the whole test suite on the Vulkan device
# (lavapipe where there is no GPU) with the validation layer on. The last line is ctest's summary.
#   scripts/test.sh          the default build
#   scripts/test.sh --asan   also run the suite under AddressSanitizer + UBSan first (CI does)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

jobs=$(nproc)
if [ "${1:-}" = "--asan" ] || [ "${CI:-}" = "true" ]; then
    cmake --preset asan >/dev/null
    cmake --build --preset asan -j "$jobs"
    ctest --preset asan --label-exclude slow
fi
cmake --preset default >/dev/null
cmake --build --preset default -j "$jobs"
ctest --preset default
