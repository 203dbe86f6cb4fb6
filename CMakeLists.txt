cmake_minimum_required(VERSION 3.25)
project(vkface VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(VKFACE_BUILD_TESTS "Build the test suite" ON)
option(VKFACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VKFACE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(VKFACE_PRECOMPILE "Precompile the common standard and fmt headers of each target" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Warnings)
include(PrecompiledHeaders)
include(Shaders)

if(VKFACE_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()
if(VKFACE_FUZZ)
    # Coverage for libFuzzer in every library the targets reach, not only in the targets' own files.
    add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Vulkan 1.3 REQUIRED COMPONENTS glslc)
find_program(SPIRV_VAL spirv-val REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

# volk loads the Vulkan loader at run time, so a machine without one gets an error message instead of a
# dynamic-linker failure. Debian ships it as a header plus a single C file that we compile here.
find_path(VOLK_INCLUDE_DIR volk.h REQUIRED)
add_library(vkface_volk STATIC ${VOLK_INCLUDE_DIR}/volk.c)
target_include_directories(vkface_volk SYSTEM PUBLIC ${VOLK_INCLUDE_DIR})
target_compile_definitions(vkface_volk PUBLIC VK_NO_PROTOTYPES)
target_link_libraries(vkface_volk PUBLIC Vulkan::Headers ${CMAKE_DL_LIBS})
set_target_properties(vkface_volk PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Modules, in dependency order (ARCHITECTURE.md: who may use whom). tools/ links whichever exist.
# VKFACE_SKIP_MODULES (a developer setting) leaves modules out of a build folder, with their tests.
set(VKFACE_MODULES core rig kernels engine face api renderer capture align synth stream train live)
set(VKFACE_SKIP_MODULES "" CACHE STRING "Modules to leave out of this build (developer setting)")
foreach(module IN LISTS VKFACE_MODULES)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT module IN_LIST VKFACE_SKIP_MODULES)
        add_subdirectory(${module})
    endif()
endforeach()
add_subdirectory(tools)
include(Library) # libvkface, its headers and its install rules (docs/DEVELOPING.md)

if(VKFACE_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    include(GoogleTest)
    add_subdirectory(tests)
endif()
include(Bundle) # the GPU bundle's programs and its test (docs/DEVELOPING.md)
