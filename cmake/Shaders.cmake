# Compiles GLSL shaders to SPIR-V at build time (glslc, warnings as errors), validates each with spirv-val,
# and embeds the words in a static library with a lookup by file name. Shaders are found by globbing, so
# adding `kernels/foo.comp` makes `findShader("foo")` work without editing any list.
#
#   vkface_embed_shaders(TARGET name NAMESPACE ns SOURCES files... INCLUDE_DIRS dirs...
#                        [F16_VARIANTS names...] [DEPENDS headers...])
#
# Each name in F16_VARIANTS (a kernel's file name without extension) is compiled a second time with
# VKFACE_F16=1 defined and embedded as <name>_f16; each in PLAIN_VARIANTS with VKFACE_NO_SUBGROUPS=1, as
# <name>_plain, for devices without subgroup arithmetic.

set(VKFACE_SHADER_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/EmbedSpirv.cmake)

function(vkface_embed_shaders)
    cmake_parse_arguments(ARG "" "TARGET;NAMESPACE" "SOURCES;INCLUDE_DIRS;DEPENDS;F16_VARIANTS;PLAIN_VARIANTS" ${ARGN})
    set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv)
    file(MAKE_DIRECTORY ${spv_dir})
    set(include_flags)
    foreach(dir IN LISTS ARG_INCLUDE_DIRS)
        list(APPEND include_flags -I${dir})
    endforeach()

    set(spv_files)
    set(names)
    foreach(src IN LISTS ARG_SOURCES)
        get_filename_component(name ${src} NAME_WE)
        get_filename_component(ext ${src} EXT)
        string(SUBSTRING ${ext} 1 -1 stage)
        if(NOT stage STREQUAL "comp")
            set(name "${name}_${stage}")
        endif()
        set(variants "${name}")
        if(name IN_LIST ARG_F16_VARIANTS)
            list(APPEND variants "${name}_f16")
        endif()
        if(name IN_LIST ARG_PLAIN_VARIANTS)
            list(APPEND variants "${name}_plain")
        endif()
        foreach(variant IN LISTS variants)
            set(defines)
            if(variant MATCHES "_f16$")
                set(defines -DVKFACE_F16=1)
            elseif(variant MATCHES "_plain$")
                set(defines -DVKFACE_NO_SUBGROUPS=1)
            endif()
            set(spv ${spv_dir}/${variant}.spv)
            add_custom_command(
                OUTPUT ${spv}
                COMMAND Vulkan::glslc --target-env=vulkan1.2 -Werror -O ${include_flags} ${defines}
                        -MD -MF ${spv}.d -o ${spv} ${src}
                COMMAND ${SPIRV_VAL} --target-env vulkan1.2 ${spv}
                DEPENDS ${src} ${ARG_DEPENDS}
                DEPFILE ${spv}.d
                COMMENT "GLSL ${variant}"
                VERBATIM)
            list(APPEND spv_files ${spv})
            list(APPEND names ${variant})
        endforeach()
    endforeach()

    set(generated ${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_embedded.cpp)
    add_custom_command(
        OUTPUT ${generated}
        COMMAND ${CMAKE_COMMAND} -DOUTPUT=${generated} -DNAMESPACE=${ARG_NAMESPACE} "-DNAMES=${names}"
                -DSPV_DIR=${spv_dir} -P ${VKFACE_SHADER_EMBED_SCRIPT}
        DEPENDS ${spv_files} ${VKFACE_SHADER_EMBED_SCRIPT}
        COMMENT "Embedding SPIR-V for ${ARG_TARGET}"
        VERBATIM)
    add_library(${ARG_TARGET} STATIC ${generated})
    set_target_properties(${ARG_TARGET} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
