#!/usr/bin/env bash
# Sets up a fresh machine, builds vkface and runs the main job on its embedded default, with no camera or
# headset needed. Until the live pipeline (`vkface run`) exists, the main job is the benchmark of the
# default network: `vkface bench` (see README.md). Extra arguments go to vkface.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)" --target vkface
exec build/tools/vkface "${@:-bench}"
