#!/usr/bin/env bash
# Puts the GPU bundle together: one folder that runs scripts/gpu-check.sh on a Linux machine with a Vulkan
# driver and nothing else (docs/DEVELOPING.md, "The GPU bundle"). Usually run by the build:
#   cmake --build --preset default --target gpu_bundle        # -> build/gpu-bundle/
#   scripts/make-bundle.sh BIN_DIR OUT_DIR                     # BIN_DIR: build/bundle-build/bin
# It checks what it puts there: every program needs nothing but glibc (libc, libm, libdl, libpthread) and
# libgcc_s, no symbol
# newer than VKFACE_BUNDLE_GLIBC (default 2.34), and the folder stays within 48 MiB. The folder is made beside
# OUT_DIR and renamed over it, so a failed run leaves the old one whole.
set -euo pipefail

if [[ $# -ne 2 ]]; then
    echo "usage: scripts/make-bundle.sh BIN_DIR OUT_DIR (BIN_DIR holds the bundle's programs: build/bundle-build/bin)" >&2
    exit 2
fi
bin_dir=$1
out_dir=${2%/}
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
glibc_max=${VKFACE_BUNDLE_GLIBC:-2.34}
size_max=$((48 * 1024 * 1024))
loader=${VKFACE_BUNDLE_LOADER:-/usr/lib/x86_64-linux-gnu/libvulkan.so.1}

for tool in objdump readelf strip; do
    command -v "$tool" >/dev/null || { echo "make-bundle: $tool is missing; install binutils" >&2; exit 1; }
done
programs=(vkface ops_tests engine_tests face_tests)
for p in "${programs[@]}"; do
    [[ -x $bin_dir/$p ]] || { echo "make-bundle: $bin_dir/$p is missing; build the target gpu_bundle" >&2; exit 1; }
done
[[ -r $loader ]] || { echo "make-bundle: no Vulkan loader at $loader; install libvulkan1 (or set VKFACE_BUNDLE_LOADER)" >&2; exit 1; }

tmp="$out_dir.tmp.$$"
trap 'rm -rf "$tmp"' EXIT
rm -rf "$tmp"
mkdir -p "$tmp/bin" "$tmp/tests" "$tmp/lib"
cp "$bin_dir/vkface" "$tmp/bin/vkface"
for p in ops_tests engine_tests face_tests; do
    cp "$bin_dir/$p" "$tmp/tests/$p"
done
# Line tables stay out (the size); the symbol table stays, so backtraces still name functions.
strip --strip-debug "$tmp/bin/vkface" "$tmp"/tests/*
cp -L "$loader" "$tmp/lib/libvulkan.so.1"
cp "$repo/scripts/gpu-check.sh" "$tmp/gpu-check.sh"
chmod +x "$tmp/gpu-check.sh"

# What each file needs from the system: only glibc, and no newer symbol versions than glibc_max.
allowed='^(libc\.so\.6|libm\.so\.6|libdl\.so\.2|libpthread\.so\.0|libgcc_s\.so\.1|ld-linux-x86-64\.so\.2)$'
newest=0
report="$tmp/GLIBC.txt"
{
    echo "What the bundle's files need from the machine (made by scripts/make-bundle.sh on $(date -u +%F))."
    echo "Besides these, only a Vulkan driver (ICD) is needed: the loader is lib/libvulkan.so.1."
    echo
} >"$report"
for f in "$tmp"/bin/* "$tmp"/tests/* "$tmp"/lib/*; do
    name=${f#"$tmp"/}
    needed=$(readelf -d "$f" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
    for lib in $needed; do
        if ! [[ $lib =~ $allowed ]]; then
            echo "make-bundle: $name needs $lib, which the bundle cannot count on (link it statically)" >&2
            exit 1
        fi
    done
    version=$(objdump -T "$f" | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -uV | tail -1)
    cxx=$(objdump -T "$f" | grep -o 'GLIBCXX_[0-9.]*\|CXXABI_[0-9.]*' | sort -u | head -1 || true)
    if [[ -n $cxx ]]; then
        echo "make-bundle: $name needs the system's libstdc++ ($cxx); link it with -static-libstdc++" >&2
        exit 1
    fi
    printf '%-22s glibc %-5s needs: %s\n' "$name" "$version" "$(echo $needed)" >>"$report"
    if [[ $(printf '%s\n%s\n' "$version" "$newest" | sort -V | tail -1) == "$version" ]]; then
        newest=$version
    fi
done
if [[ $(printf '%s\n%s\n' "$newest" "$glibc_max" | sort -V | tail -1) != "$glibc_max" ]]; then
    echo "make-bundle: the bundle needs glibc $newest, newer than $glibc_max (see $report)" >&2
    exit 1
fi
{
    echo
    echo "newest glibc symbol version: $newest"
    echo "glibc 2.34 or newer: Ubuntu 22.04 and later, Debian 12 and later, RHEL / Rocky / Alma 9, Fedora 35 and"
    echo "later, Amazon Linux 2023. Not: Ubuntu 20.04 (2.31), Debian 11 (2.31), RHEL 8 (2.28), Amazon Linux 2 (2.26)."
} >>"$report"

cat >"$tmp/README.txt" <<EOF
vkface GPU check (built $(date -u +%F) from $(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo "an unknown commit")).

  ./gpu-check.sh OUT_DIR        # everything goes to OUT_DIR; the last lines say what passed and failed

Needs glibc $newest or newer (GLIBC.txt) and a Vulkan driver; brings its own Vulkan loader (lib/), which
VKFACE_VULKAN_LOADER overrides. ./gpu-check.sh --help lists the options.
EOF

size=$(du -sb "$tmp" | cut -f1)
if ((size > size_max)); then
    echo "make-bundle: the bundle is $((size / 1048576)) MiB, more than 48 MiB" >&2
    exit 1
fi
(cd "$tmp" && find . -type f ! -name SHA256SUMS | sort | xargs sha256sum >SHA256SUMS)
rm -rf "$out_dir"
mv "$tmp" "$out_dir"
trap - EXIT
echo "bundle: $out_dir ($((size / 1024)) KiB, glibc $newest or newer)"
