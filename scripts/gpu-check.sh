#!/usr/bin/env bash
# The GPU check: what vkface does on this machine's Vulkan device, everything written to OUT_DIR. It runs from
# the GPU bundle (scripts/make-bundle.sh copies it to the bundle's top folder; docs/DEVELOPING.md):
#   1. devices      the device vkface picks, its features and limits (devices.txt), the ICDs seen (icd.txt)
#   2. kernels      every kernel test program against the double-precision CPU reference (tests/*.log, *.xml):
#                   subgroup and plain paths, fp32, fp16 and int8 weights; any mismatch fails the check
#   3. bench        `vkface bench --all-networks --tune`, then each network at each weight precision, with the
#                   per-kernel tables and Chrome traces (bench/); outputs checked against the CPU reference
#                   (the bundle has no OpenCV, so no OpenCV peer is timed: the tables say so)
#   4. render       the renderer's offscreen frame rate (render-bench.txt)
#   5. train        training steps (`vkface train-bench`), shipped and paper configurations, checked then timed
# summary.txt has one line per step; the last line says what failed. Exit status: 0 when every step passed,
# 1 when one failed, 2 when there is no usable Vulkan device (one line says what to do).
set -uo pipefail

usage() {
    cat <<'EOF'
usage: gpu-check.sh [--quick] [--allow-cpu] OUT_DIR
  --quick      a short run (small networks, few runs, a subset of the kernel cases): the lavapipe test's mode
  --allow-cpu  accept a CPU Vulkan device (lavapipe); otherwise a machine whose only device is a CPU fails
environment: VKFACE_VULKAN_LOADER (default: the bundle's lib/libvulkan.so.1), VKFACE_DEVICE (an index or part
of a name), VKFACE_VALIDATION (default off: the bundle has no validation layer), VK_ICD_FILENAMES
EOF
}

quick=0
allow_cpu=0
out=
while [[ $# -gt 0 ]]; do
    case $1 in
    --quick) quick=1 ;;
    --allow-cpu) allow_cpu=1 ;;
    -h | --help) usage; exit 0 ;;
    -*) echo "gpu-check: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [[ -z $out ]] || { echo "gpu-check: one OUT_DIR only" >&2; exit 2; }; out=$1 ;;
    esac
    shift
done
[[ -n $out ]] || { usage >&2; exit 2; }

bundle=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
vkface=$bundle/bin/vkface
if [[ ! -x $vkface ]]; then
    echo "gpu-check: no $vkface: run the copy of this script inside the GPU bundle (scripts/make-bundle.sh)" >&2
    exit 2
fi
mkdir -p "$out" || { echo "gpu-check: cannot create $out" >&2; exit 2; }
out=$(cd "$out" && pwd)
mkdir -p "$out/tests" "$out/bench" "$out/cache"
: >"$out/summary.txt"

export VKFACE_VULKAN_LOADER=${VKFACE_VULKAN_LOADER:-$bundle/lib/libvulkan.so.1}
export VKFACE_VALIDATION=${VKFACE_VALIDATION:-off}
export VKFACE_CACHE_DIR=$out/cache          # roofline, tunings, pipeline caches: this run's, not the user's
export VKFACE_TEST_CACHE_DIR=$out/cache/tests

start=$SECONDS
failed=()

log() { echo "gpu-check: $*" | tee -a "$out/gpu-check.log"; }

# record STEP STATUS SECONDS DETAIL: one line of summary.txt
record() {
    printf '%-8s %-24s %5ss  %s\n' "$2" "$1" "$3" "$4" | tee -a "$out/summary.txt"
    [[ $2 != FAIL ]] || failed+=("$1")
}

# run STEP LIMIT LOG COMMAND...: the command under a time limit, its output in LOG
run() {
    local step=$1 limit=$2 logfile=$3
    shift 3
    local t0=$SECONDS status
    timeout --kill-after=10 "$limit" "$@" >"$logfile" 2>&1
    status=$?
    local took=$((SECONDS - t0))
    if ((status == 124 || status == 137)); then
        record "$step" FAIL "$took" "took more than ${limit}s (killed): ${logfile#"$out"/}"
    elif ((status != 0)); then
        record "$step" FAIL "$took" "exit $status: $(grep -v '^\s*$' "$logfile" | tail -1 | cut -c1-160) (${logfile#"$out"/})"
    else
        record "$step" PASS "$took" "${logfile#"$out"/}"
    fi
    return $status
}

# Time limits (seconds) that keep a full run on an H100 within 8 minutes; --quick only guards against hangs.
if ((quick)); then
    limit_tests=300 limit_tune=300 limit_bench=200 limit_render=200
else
    limit_tests=140 limit_tune=100 limit_bench=18 limit_render=30
fi

# 1. devices: the ICD files the loader will find, then the device. Without one nothing else can run.
# (The limits above: 30 + 140 + 100 + 9 x 18 + 30 s, under 8 minutes however slow each step is.)
{
    echo "VK_ICD_FILENAMES=${VK_ICD_FILENAMES:-} VK_DRIVER_FILES=${VK_DRIVER_FILES:-}"
    echo "loader: $VKFACE_VULKAN_LOADER"
    for d in /etc/vulkan/icd.d /usr/share/vulkan/icd.d /usr/local/share/vulkan/icd.d; do
        ls -1 "$d"/*.json 2>/dev/null
    done
    command -v nvidia-smi >/dev/null && nvidia-smi -L 2>&1
    uname -a
    ldd --version 2>&1 | head -1
} >"$out/icd.txt" 2>&1
if ! run devices 30 "$out/devices.txt" "$vkface" devices; then
    reason=$(grep -v '^\s*$' "$out/devices.txt" | tail -1)
    log "FAILED: no usable Vulkan device (${reason:-vkface devices failed}). Install the GPU's Vulkan driver (for NVIDIA: the driver with its Vulkan ICD, nvidia_icd.json in /usr/share/vulkan/icd.d or /etc/vulkan/icd.d) or point VK_ICD_FILENAMES at its ICD json; see $out/icd.txt"
    exit 2
fi
if ((!allow_cpu)) && grep -qiE '^device: .*(llvmpipe|lavapipe|cpu)' "$out/devices.txt"; then
    record devices FAIL 0 "the only device is a CPU driver: $(grep '^device:' "$out/devices.txt")"
    log "FAILED: vkface found only a CPU Vulkan device, not a GPU. Install the GPU's Vulkan ICD (for NVIDIA: nvidia_icd.json, part of the driver), or pass --allow-cpu; see $out/icd.txt"
    exit 2
fi
log "$(grep '^device:' "$out/devices.txt")"

# 2. kernels: the three test programs at once (the device is shared; the CPU reference is most of the time),
# one gtest XML report each. Without the validation layer (the bundle has none) the cases that need it are left
# out. --quick runs one case in ten of each program (gtest's sharding: every suite keeps some).
exclude=()
if [[ $VKFACE_VALIDATION == off ]]; then
    exclude+=('ValidationLayer.*' 'DeviceTest.DescribesTheDeviceAndItsLimits')
fi
# --quick: the tuner's own case times dozens of pipelines; step 3 tunes through vkface bench anyway.
((!quick)) || exclude+=('TuningTest.*')
programs=(ops_tests engine_tests face_tests)
for program in "${programs[@]}"; do
    (
        args=(--gtest_output="xml:$out/tests/$program.xml")
        ((${#exclude[@]} == 0)) || args+=(--gtest_filter="-$(IFS=:; echo "${exclude[*]}")")
        if ((quick)); then
            export GTEST_TOTAL_SHARDS=10 GTEST_SHARD_INDEX=0
        fi
        t0=$SECONDS
        timeout --kill-after=10 "$limit_tests" "$bundle/tests/$program" "${args[@]}" >"$out/tests/$program.log" 2>&1
        echo "$? $((SECONDS - t0))" >"$out/tests/$program.status"
    ) &
done
wait
for program in "${programs[@]}"; do
    read -r status took <"$out/tests/$program.status"
    logfile=$out/tests/$program.log
    if ((status == 124 || status == 137)); then
        record "kernels: $program" FAIL "$took" "took more than ${limit_tests}s (killed): tests/$program.log"
    elif ((status != 0)); then
        record "kernels: $program" FAIL "$took" "exit $status: $(grep -c '^\[  FAILED  \] [A-Z]' "$logfile") failed (tests/$program.log)"
        grep '^\[  FAILED  \] [A-Z]' "$logfile" | sed "s/^/gpu-check: $program: /" | tee -a "$out/gpu-check.log"
    else
        record "kernels: $program" PASS "$took" "$(grep '^\[  PASSED  \]' "$logfile") (tests/$program.log)"
    fi
done

# 3. bench: the whole frame tuned on this device (tilings cached in $out/cache, used by the later runs), then
# each network at each weight precision with its per-kernel table and trace. --quick (a CPU driver compiles
# each candidate tiling's pipeline slowly) tunes one small fully connected layer instead, and runs the frame
# and one network, small, untuned.
if ((quick)); then
    bench=(--config small --runs 3 --warmup 1)
    networks=(mouth)
    precisions=(int8 fp16)
    run "bench: model fc" 60 "$out/bench/fc-model.txt" "$vkface" model fc --sizes 96,40 --out "$out/bench/fc.onnx"
    run "bench: fc --tune" "$limit_tune" "$out/bench/fc-tune.txt" \
        "$vkface" bench --model "$out/bench/fc.onnx" --tune --tune-runs 1 --runs 3 --warmup 1 --trace "$out/bench/fc-tune.trace.json"
    run "bench: frame" "$limit_bench" "$out/bench/all-networks.txt" \
        "$vkface" bench --all-networks "${bench[@]}" --trace "$out/bench/all-networks.trace.json"
else
    bench=()
    networks=(mouth neutral eye)
    precisions=(int8 fp16 fp32)
    run "bench: frame --tune" "$limit_tune" "$out/bench/all-networks-tune.txt" \
        "$vkface" bench --all-networks --tune --trace "$out/bench/all-networks-tune.trace.json"
fi
for n in "${networks[@]}"; do
    for p in "${precisions[@]}"; do
        run "bench: $n $p" "$limit_bench" "$out/bench/$n-$p.txt" \
            "$vkface" bench --network "$n" --precision "$p" "${bench[@]}" --trace "$out/bench/$n-$p.trace.json"
    done
done

# 4. render: offscreen frames of the reference head.
if ((quick)); then
    render=(--frames 5 --warmup 1 --width 160 --height 120)
else
    render=()
fi
run "render: offscreen" "$limit_render" "$out/render-bench.txt" "$vkface" render-bench "${render[@]}"

# 5. train: training steps of the mouth network (forward, L2 loss, backward, AdaGrad at batch 64) on this device,
# each checked first (the loss of a repeated batch must fall), then timed: the shipped configuration and the
# paper's, with the per-kernel profile (`vkface train-bench`; an epoch of 36,000 samples is 562 steps).
# --quick: the small configuration, a few steps.
if ((quick)); then
    run "train: step small" "$limit_bench" "$out/train-small.txt" \
        "$vkface" train-bench --shapes small --filters 4 --hidden 48 --outputs 50 --steps 3
else
    run "train: step shipped" "$limit_bench" "$out/train-shipped.txt" \
        "$vkface" train-bench --shapes shipped --filters 16 --hidden 192 --outputs 50 --steps 20 --profile
    run "train: step paper" "$limit_bench" "$out/train-paper.txt" \
        "$vkface" train-bench --shapes paper --steps 10 --profile
fi

total=$((SECONDS - start))
if ((${#failed[@]})); then
    log "FAILED: ${failed[*]} (${total}s; $out/summary.txt)"
    echo "FAILED: ${failed[*]}" >>"$out/summary.txt"
    exit 1
fi
log "all steps passed in ${total}s ($out/summary.txt)"
echo "PASSED in ${total}s" >>"$out/summary.txt"
