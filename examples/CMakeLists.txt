# The example application, built against an installed vkface, as another project would:
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=<vkface's prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(vkface_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(vkface 0.1 CONFIG REQUIRED)
find_package(Vulkan REQUIRED) # the application's own use of Vulkan, through the system's loader
message(STATUS "vkface ${vkface_VERSION} from ${vkface_DIR}")

add_executable(face_tracker face_tracker.cpp)
target_link_libraries(face_tracker PRIVATE vkface::vkface Vulkan::Vulkan)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    # `VkFooInfo info{VK_STRUCTURE_TYPE_FOO}` zero-fills the rest, as the Vulkan idiom intends.
    target_compile_options(face_tracker PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wold-style-cast -Werror
                                                -Wno-missing-field-initializers)
endif()
