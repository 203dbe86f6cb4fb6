# The standard library and fmt headers that nearly every file of the project includes, precompiled once per
# target: parsing them took about a third of each file's compile time, and the two builds CI makes (the
# sanitizer build and the default one) are most of its run.
set(VKFACE_PRECOMPILED_HEADERS
    <algorithm> <array> <chrono> <cstddef> <cstdint> <cstring> <filesystem> <functional> <map> <memory>
    <optional> <set> <span> <string> <string_view> <utility> <variant> <vector> <fmt/format.h>)

# vkface_precompile(target [more headers...]): the common headers, or (with arguments) only those named,
# added to the target's precompiled set (tests add GoogleTest's).
function(vkface_precompile target)
    if(NOT VKFACE_PRECOMPILE)
        return()
    endif()
    if(ARGN)
        target_precompile_headers(${target} PRIVATE ${ARGN})
    else()
        target_precompile_headers(${target} PRIVATE ${VKFACE_PRECOMPILED_HEADERS})
    endif()
endfunction()
