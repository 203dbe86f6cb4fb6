#!/usr/bin/env bash
# vkface as an installed package (ctest: library.InstalledPackageExample, tests/library/CMakeLists.txt): installs
# the build into a temporary prefix, checks what is there (the public headers and no internal ones, both
# libraries, a libvkface.so that exports only the public API, the program and its version), builds examples/
# out of tree against the prefix with find_package, runs it on lavapipe with validation on, and checks its
# weights against this build's face model on the same frames and models (library_reference). Then the
# pkg-config file: a small program compiled and linked with its flags, shared and static.
#   tests/library/install_test.sh BUILD_DIR LIBRARY_REFERENCE
set -uo pipefail

build=${1:?usage: install_test.sh BUILD_DIR LIBRARY_REFERENCE}
reference=${2:?usage: install_test.sh BUILD_DIR LIBRARY_REFERENCE}
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
icd=${VKFACE_LIBRARY_TEST_ICD:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}
work=$(mktemp -d /tmp/vkface-library-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
errors=0
fail() {
    echo "library test: FAILED: $*" >&2
    errors=$((errors + 1))
}
# run LOG COMMAND...: runs it with its output in LOG, shown when it fails
run() {
    local log=$1
    shift
    if ! "$@" >"$log" 2>&1; then
        fail "$* (exit status $?)"
        cat "$log" >&2
        return 1
    fi
}
expect() { # FILE PATTERN WHAT
    grep -qE "$2" "$1" || fail "$3: no line matching '$2' in ${1#"$work"/}"
}

version=$(sed -nE 's/^project\(vkface VERSION ([0-9.]+).*/\1/p' "$repo/CMakeLists.txt")
[[ -n $version ]] || fail "no version in the project() line of CMakeLists.txt"

run "$work/install.log" cmake --install "$build" --prefix "$prefix" || exit 1
[[ -f $prefix/include/vkface/vkface.hpp ]] || fail "include/vkface/vkface.hpp is not installed"
installed_includes=$(cd "$prefix/include" && ls)
[[ $installed_includes == vkface ]] || fail "include/ holds more than vkface/ (internal headers?): $installed_includes"
lib=$(find "$prefix" -name libvkface.so -print -quit)
[[ -n $lib ]] || { fail "libvkface.so is not installed"; exit 1; }
libdir=$(dirname "$lib")
[[ -f $libdir/libvkface.a ]] || fail "libvkface.a is not installed"
[[ -f $libdir/cmake/vkface/vkfaceConfig.cmake && -f $libdir/pkgconfig/vkface.pc ]] || fail "package files missing"
# Only the public API: vkface's own vk* function pointers (volk) would clash with the application's loader.
exported=$(nm -D --defined-only "$lib" | awk '{print $3}')
leaked=$(grep -E '^vk' <<<"$exported" | head -3)
[[ -z $leaked ]] && grep -q . <<<"$exported" || fail "libvkface.so exports Vulkan names: $leaked"
grep -q 'vkface::FaceTracker::create' <<<"$(c++filt <<<"$exported")" || fail "libvkface.so lacks FaceTracker::create"
grep -q 'vkface::graph::' <<<"$(c++filt <<<"$exported")" && fail "libvkface.so exports internals (vkface::graph)"
run "$work/version.log" "$prefix/bin/vkface" --version
expect "$work/version.log" "^vkface $version\$" "vkface --version"

# The example, out of tree, against the prefix.
start=$SECONDS
run "$work/configure.log" cmake -S "$repo/examples" -B "$work/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    "-DCMAKE_PREFIX_PATH=$prefix" || exit 1
expect "$work/configure.log" "vkface $version from $prefix" "find_package"
run "$work/build.log" cmake --build "$work/example" || exit 1
echo "library test: the example configured and built out of tree in $((SECONDS - start)) s"

# Models written by the installed program, which carry blendshape_names for other tools.
mkdir -p "$work/models" "$work/out"
for network in mouth neutral eye; do
    run "$work/model.log" "$prefix/bin/vkface" model init --network $network --config small --seed 7 \
        -o "$work/models/$network.onnx"
done
grep -qa 'blendshape_names' "$work/models/mouth.onnx" && grep -qa '\["jawOpen","jawForward"' "$work/models/mouth.onnx" ||
    fail "mouth.onnx carries no blendshape_names array"

export VK_ICD_FILENAMES=$icd VKFACE_CACHE_DIR=$work/cache
run "$work/example.log" "$work/example/face_tracker" --models "$work/models" --frames 6 --out "$work/out" --validation
expect "$work/example.log" "^vkface $version on " "the example's device"
expect "$work/example.log" "^models: trained models from $work/models" "the example's models"
expect "$work/example.log" "^frames: 6, host and device weights equal" "the example's weights"
expect "$work/example.log" "^the application's device works after vkface is gone" "the application's device"
expect "$work/example.log" "^validation messages: 0$" "validation"
run "$work/reference.log" "$reference" "$work/models" "$work/out"
expect "$work/reference.log" "6 frames, 0 weights differ" "the weights against this build's face model"

# pkg-config: a program that uses the public API, linked with libvkface.so and then with libvkface.a.
export PKG_CONFIG_PATH=$libdir/pkgconfig
[[ $(pkg-config --modversion vkface) == "$version" ]] || fail "pkg-config --modversion vkface is not $version"
cat >"$work/pc.cpp" <<'PROGRAM'
// Calls Vulkan through the loader itself, as an application does: libvkface's own vk* pointers (volk) must not
// take the place of the loader's functions, in the shared library or in the static one.
#include <vkface/vkface.hpp>
#include <vulkan/vulkan.h>
#include <cstdio>
int main() {
    std::uint32_t api = 0;
    const bool loader = vkEnumerateInstanceVersion(&api) == VK_SUCCESS && api >= VK_API_VERSION_1_1;
    std::printf("%s %zu %s %s\n", vkface::version(), vkface::FaceTracker::shapeNames().size(),
                vkface::Device::requiredFeatures().at(0).c_str(), loader ? "loader" : "no-loader");
}
PROGRAM
read -ra shared_flags <<<"$(pkg-config --cflags --libs vkface)"
run "$work/pc.log" c++ "$work/pc.cpp" "${shared_flags[@]}" -o "$work/pc_shared" &&
    run "$work/pc_shared.log" env LD_LIBRARY_PATH="$libdir" "$work/pc_shared" &&
    expect "$work/pc_shared.log" "^$version 57 timelineSemaphore loader\$" "pkg-config, shared"
read -ra static_flags <<<"$(pkg-config --static --cflags --libs vkface)"
run "$work/pc.log" c++ "$work/pc.cpp" "${static_flags[@]/-lvkface/$libdir/libvkface.a}" -o "$work/pc_static" &&
    run "$work/pc_static.log" "$work/pc_static" &&
    expect "$work/pc_static.log" "^$version 57 timelineSemaphore loader\$" "pkg-config, static"

cat "$work/example.log" "$work/reference.log"
if ((errors > 0)); then
    echo "library test: $errors failure(s)" >&2
    exit 1
fi
echo "library test: passed"
