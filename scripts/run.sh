#!/usr/bin/env bash
# Sets up a fresh machine, builds vkface and runs the main job on its embedded default, with no camera or
# headset needed: `vkface run`, 25 s of a held-out synthetic user, written to vkface-run/ (see README.md).
# Extra arguments go to `vkface run`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)" --target vkface
exec build/tools/vkface run "$@"
