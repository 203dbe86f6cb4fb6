#!/usr/bin/env bash
# Where a CPU Vulkan driver's JIT code spends its time: samples a running command with perf, copies the
# driver's generated machine code out of the process with gdb, and disassembles it, so that the hottest
# instructions of a kernel can be read (lavapipe writes no symbol map for perf, which otherwise shows its code
# only as `[JIT] tid ...` addresses). A developer tool; CI does not run it.
#
#   scripts/jit-profile.sh [-w WAIT] [-s SECONDS] [-o DIR] -- COMMAND [ARGS...]
#
# COMMAND should run the kernels of interest for longer than WAIT + SECONDS, e.g.
#   scripts/jit-profile.sh -o /tmp/fc1 -- build/tools/vkface bench --model fc1.onnx --runs 3000
# Writes DIR/jit.s (the disassembly of every anonymous executable mapping), DIR/hot.txt (the hottest
# addresses, each with its share of the samples and its instruction) and DIR/functions.txt (the samples per
# stretch of code between two returns: the kernel's body, the driver's out-of-line texel fetches), and prints
# the top of both. Needs perf, gdb and objdump (Debian: linux-perf, gdb, binutils) and python3; gdb must be
# allowed to attach to the command (the same user, and kernel.yama.ptrace_scope 0, or root).
set -euo pipefail

wait_s=10
seconds=3
out=jit-profile
while getopts "w:s:o:h" opt; do
    case "$opt" in
    w) wait_s=$OPTARG ;;
    s) seconds=$OPTARG ;;
    o) out=$OPTARG ;;
    *)
        sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
        exit 2
        ;;
    esac
done
shift $((OPTIND - 1))
[ "${1:-}" = "--" ] && shift
if [ $# -eq 0 ]; then
    echo "jit-profile: no command given; usage: $0 [-w WAIT] [-s SECONDS] [-o DIR] -- COMMAND [ARGS...]" >&2
    exit 2
fi
for tool in perf gdb objdump python3; do
    if ! command -v "$tool" >/dev/null; then
        echo "jit-profile: '$tool' is not installed (Debian packages: linux-perf, gdb, binutils, python3)" >&2
        exit 1
    fi
done
mkdir -p "$out"

"$@" >"$out/command.log" 2>&1 &
pid=$!
cleanup() { kill "$pid" 2>/dev/null || true; }
trap cleanup EXIT
sleep "$wait_s"
if ! kill -0 "$pid" 2>/dev/null; then
    echo "jit-profile: the command ended within $wait_s s, before the profile began (its output:" \
        "$out/command.log); give it more work or a shorter -w" >&2
    exit 1
fi
if ! perf record -q -e cpu-clock -p "$pid" -o "$out/perf.data" -- sleep "$seconds" >"$out/perf.log" 2>&1; then
    echo "jit-profile: perf could not sample the command (see $out/perf.log; as a user, perf may need" \
        "kernel.perf_event_paranoid <= 1)" >&2
    exit 1
fi

# The driver's code lives in anonymous executable mappings; copy each one out while the process still runs.
mapfile -t regions < <(awk '$2 ~ /^r-xp$/ && $4 == "00:00" && $5 == 0 && NF == 5 {print $1}' "/proc/$pid/maps")
if [ ${#regions[@]} -eq 0 ]; then
    echo "jit-profile: the command has no anonymous executable memory: is it running on a CPU Vulkan driver?" >&2
    exit 1
fi
gdb_args=()
for r in "${regions[@]}"; do
    gdb_args+=(-ex "dump binary memory $out/jit_${r%-*}.bin 0x${r%-*} 0x${r#*-}")
done
if ! gdb -p "$pid" -batch "${gdb_args[@]}" >"$out/gdb.log" 2>&1 || ! ls "$out"/jit_*.bin >/dev/null 2>&1; then
    echo "jit-profile: gdb could not copy the code out of the process (see $out/gdb.log: attaching may need" \
        "kernel.yama.ptrace_scope 0 or root)" >&2
    exit 1
fi
cleanup
trap - EXIT

: >"$out/jit.s"
for f in "$out"/jit_*.bin; do
    base=$(basename "$f" .bin)
    objdump -D -b binary -m i386:x86-64 --adjust-vma="0x${base#jit_}" "$f" >>"$out/jit.s"
    rm -f "$f"
done
perf report -i "$out/perf.data" --sort sym --stdio -n 2>/dev/null | awk '/^ *[0-9.]+%/ {print $2, $NF}' \
    >"$out/samples.txt"

python3 - "$out" <<'EOF'
import bisect, re, sys
out = sys.argv[1]
ins = []
for line in open(f"{out}/jit.s"):
    m = re.match(r"\s+([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line)
    if m and m.group(2):
        ins.append((int(m.group(1), 16), m.group(2).strip()))
addresses = [a for a, _ in ins]
text = dict(ins)
# Stretches of code: each begins after a return (or at the start of a mapping).
starts, previous = [], None
for a, t in ins:
    if previous is None or previous.startswith("ret") or a - previous_address > 16:
        starts.append(a)
    if not t.startswith(("nop", "data16", "xchg", "int3", "(bad)")):
        previous = t
    previous_address = a
counts, total = {}, 0
for line in open(f"{out}/samples.txt"):
    count, where = line.split()
    total += int(count)
    if where.startswith("0x"):
        address = int(where, 16)
        if addresses and addresses[0] <= address <= addresses[-1]:
            counts[address] = counts.get(address, 0) + int(count)
samples = {a: 100.0 * c / max(total, 1) for a, c in counts.items()}
jit = sum(samples.values())
with open(f"{out}/hot.txt", "w") as f:
    for address, share in sorted(samples.items(), key=lambda x: -x[1])[:60]:
        f.write(f"{share:6.2f}%  {address:x}  {text.get(address, '?')}\n")
functions = {}
for address, share in samples.items():
    start = starts[bisect.bisect_right(starts, address) - 1]
    functions[start] = functions.get(start, 0.0) + share
with open(f"{out}/functions.txt", "w") as f:
    for start, share in sorted(functions.items(), key=lambda x: -x[1]):
        i = bisect.bisect_right(starts, start)
        end = starts[i] if i < len(starts) else addresses[-1] + 1
        count = sum(1 for a in addresses[bisect.bisect_left(addresses, start):bisect.bisect_left(addresses, end)])
        calls = sum(1 for a in addresses[bisect.bisect_left(addresses, start):bisect.bisect_left(addresses, end)]
                    if text[a].startswith("call"))
        f.write(f"{share:6.2f}%  {start:x}  {count} instructions, {calls} calls\n")
print(f"samples in JIT code: {jit:.1f}% of {total}")
print(f"hottest stretches of code ({out}/functions.txt):")
for line in open(f"{out}/functions.txt").readlines()[:5]:
    print("  " + line.rstrip())
print(f"hottest instructions ({out}/hot.txt):")
for line in open(f"{out}/hot.txt").readlines()[:8]:
    print("  " + line.rstrip())
EOF
echo "disassembly: $out/jit.s"
