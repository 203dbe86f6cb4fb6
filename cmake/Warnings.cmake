# Warnings on and clean for the project's own targets (third-party headers are included as SYSTEM). Every
# project target comes through here, so it also gets the precompiled headers (PrecompiledHeaders.cmake).
function(vkface_warnings target)
    vkface_precompile(${target})
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                             -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
                                             -Wimplicit-fallthrough -Werror
                                             # `VkFooInfo info{VK_STRUCTURE_TYPE_FOO}` zero-fills the rest, as
                                             # the Vulkan idiom intends.
                                             -Wno-missing-field-initializers)
endfunction()
