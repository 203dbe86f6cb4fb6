#!/usr/bin/env bash
# Checks that every tracked C++ source is formatted with the repository's .clang-format. Prints the files
# that are not and exits non-zero; `clang-format -i FILE` fixes one.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
if [ ${#files[@]} -eq 0 ]; then
    echo "check-format: no tracked sources (not a git checkout?)" >&2
    exit 1
fi
bad=()
for f in "${files[@]}"; do
    if ! clang-format --dry-run -Werror "$f" >/dev/null 2>&1; then
        bad+=("$f")
    fi
done
if [ ${#bad[@]} -gt 0 ]; then
    printf 'not formatted (run clang-format -i on them):\n' >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
fi
echo "check-format: ${#files[@]} files formatted"
