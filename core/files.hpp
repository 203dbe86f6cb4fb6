// Replacing a file so that a reader (or the next run, after a crash or a full disk) finds either the old
// contents or the new, never a part: the new contents go to a temporary file in the same folder (so the
// rename cannot cross file systems), are flushed to the disk, and are then renamed over the target. On any
// failure the temporary file is removed and the target is left as it was; the error names the file, what
// failed and, for a full disk, says so.
#pragma once

#include "core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <string_view>

namespace vkface {

// Makes `bytes` (or `text`) the contents of `path`. The folder must exist.
Result<void> replaceFile(const std::filesystem::path& path, std::span<const std::byte> bytes);
Result<void> replaceFile(const std::filesystem::path& path, std::string_view text);

// For writers that take a file name (an image encoder): `write` writes the file it is given (named like the
// target, with the same extension), then that file replaces `path` as above.
Result<void> replaceFileWith(const std::filesystem::path& path,
                             const std::function<Result<void>(const std::filesystem::path&)>& write);

// The temporary file this process writes before it replaces `path`: `.<stem>.<process id>.tmp<extension>`
// beside it.
std::filesystem::path temporaryFileFor(const std::filesystem::path& path);

} // namespace vkface
