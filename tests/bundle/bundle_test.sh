#!/usr/bin/env bash
# The GPU bundle on lavapipe (ctest: bundle.GpuCheckOnLavapipe, cmake/Bundle.cmake): puts the bundle together
# from the build's bundle programs, runs its gpu-check.sh --quick in a clean environment (only PATH and the
# lavapipe ICD: nothing from the build tree, no library path), and checks what it wrote. Then the two ways the
# check must refuse to run: no ICD at all, and only a CPU device without --allow-cpu.
#   tests/bundle/bundle_test.sh BUNDLE_BIN_DIR
set -uo pipefail

bin_dir=${1:?usage: bundle_test.sh BUNDLE_BIN_DIR}
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
icd=${VKFACE_BUNDLE_TEST_ICD:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}
work=$(mktemp -d /tmp/vkface-bundle-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
errors=0
fail() {
    echo "bundle test: FAILED: $*" >&2
    errors=$((errors + 1))
}
# expect FILE PATTERN WHAT: FILE holds a line matching the extended regular expression PATTERN
expect() {
    if [[ ! -s $1 ]]; then
        fail "$3: ${1#"$work"/} is missing or empty"
    elif ! grep -qE "$2" "$1"; then
        fail "$3: no line matching '$2' in ${1#"$work"/}"
    fi
}

"$repo/scripts/make-bundle.sh" "$bin_dir" "$work/bundle" || { echo "bundle test: FAILED: make-bundle.sh" >&2; exit 1; }
size=$(du -sb "$work/bundle" | cut -f1)
((size <= 48 * 1024 * 1024)) || fail "the bundle is $size bytes, over 48 MiB"
expect "$work/bundle/GLIBC.txt" '^newest glibc symbol version: 2\.(2[0-9]|3[0-4])$' "glibc floor"

clean=(env -i PATH=/usr/bin:/bin "VK_ICD_FILENAMES=$icd")

# The check itself, quick, on lavapipe.
out=$work/out
"${clean[@]}" "$work/bundle/gpu-check.sh" --quick --allow-cpu "$out" >"$work/check.log" 2>&1
status=$?
if ((status != 0)); then
    fail "gpu-check.sh --quick exited with $status"
    cat "$work/check.log" >&2
fi
expect "$out/summary.txt" '^PASSED in [0-9]+s$' "summary"
expect "$out/summary.txt" '^PASS +train: step small' "training step"
expect "$out/train-small.txt" 'training step .*median [0-9.]+ ms.*checked first: the loss of a repeated batch fell' "training step's figure"
expect "$out/icd.txt" "^loader: $work/bundle/lib/libvulkan.so.1$" "the bundle's own loader"
expect "$out/devices.txt" '^device: ' "devices"
expect "$out/devices.txt" 'subgroup [0-9]+' "devices"
for program in ops_tests engine_tests face_tests; do
    xml=$out/tests/$program.xml
    expect "$xml" '<testsuites tests="[1-9][0-9]*" failures="0" disabled="[0-9]+" errors="0"' "kernel checks: $program"
    expect "$out/tests/$program.log" '^\[  PASSED  \] [1-9][0-9]* test' "kernel checks: $program"
done
expect "$out/tests/ops_tests.log" '^\[       OK \] .*FullyConnected' "kernel checks: the fully connected kernel"
expect "$out/tests/ops_tests.log" '^\[       OK \] .*Conv2d' "kernel checks: the convolution"
for f in all-networks fc-tune mouth-int8 mouth-fp16; do
    expect "$out/bench/$f.txt" '^device: ' "bench $f"
    expect "$out/bench/$f.txt" 'checked against the CPU reference .*tolerance' "bench $f: its check"
    expect "$out/bench/$f.txt" '^kernel +op +shapes +median us' "bench $f: the per-kernel table"
    expect "$out/bench/$f.txt" '^whole network: median [0-9.]+ ms' "bench $f: latency"
    expect "$out/bench/$f.txt" '^OpenCV DNN: not available in this build' "bench $f: the missing peer"
    expect "$out/bench/$f.trace.json" '"traceEvents"' "bench $f: trace"
done
expect "$out/bench/fc-tune.txt" '^tuning [0-9]+ layers' "bench: --tune"
expect "$out/bench/fc-tune.txt" '^tunings saved: ' "bench: --tune"
expect "$out/render-bench.txt" 'frame .*median [0-9.]+ ms' "render-bench"

# No ICD at all: exit status 2 and one line that says what to do.
env -i PATH=/usr/bin:/bin "VK_ICD_FILENAMES=$work/none.json" "$work/bundle/gpu-check.sh" "$work/none" >"$work/none.log" 2>&1
status=$?
((status == 2)) || fail "with no Vulkan ICD gpu-check.sh exited with $status, not 2"
expect "$work/none.log" '^gpu-check: FAILED: no usable Vulkan device .*Install the GPU.s Vulkan driver' "no ICD"

# Only lavapipe, without --allow-cpu: refused, exit status 2.
"${clean[@]}" "$work/bundle/gpu-check.sh" "$work/cpu" >"$work/cpu.log" 2>&1
status=$?
((status == 2)) || fail "with only a CPU device gpu-check.sh exited with $status, not 2"
expect "$work/cpu.log" '^gpu-check: FAILED: vkface found only a CPU Vulkan device' "only a CPU device"

if ((errors)); then
    echo "bundle test: $errors checks failed; gpu-check's output: $out" >&2
    trap - EXIT
    exit 1
fi
echo "bundle test: passed ($((size / 1024)) KiB bundle; gpu-check --quick: $(tail -1 "$out/summary.txt"))"
