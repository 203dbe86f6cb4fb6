# The Vulkan compute engine: device context, memory, pipelines, recording, and one host op per kernel.
file(GLOB engine_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/ops/*.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/layers/*.cpp)
add_library(vkface_engine STATIC ${engine_sources})
target_include_directories(vkface_engine PUBLIC ${PROJECT_SOURCE_DIR})
find_package(SPIRV-Tools REQUIRED)
find_package(nlohmann_json REQUIRED)
target_link_libraries(vkface_engine
    PUBLIC vkface_core vkface_volk vkface_kernels fmt::fmt Threads::Threads
    PRIVATE SPIRV-Tools-static nlohmann_json::nlohmann_json)
target_include_directories(vkface_engine SYSTEM PRIVATE /usr/include/glm)
vkface_warnings(vkface_engine)
# ONNX import and export (onnx.hpp): Debian's ONNX protobuf library. GLOBAL, because the static library's
# users link it too, and the tests use the ONNX checker (target onnx).
find_package(Protobuf REQUIRED GLOBAL)
find_package(ONNX REQUIRED GLOBAL)
target_link_libraries(vkface_engine PRIVATE onnx_proto)
if(VKFACE_FUZZ)
    # Coverage feedback for the fuzz targets (tests/fuzz) from the code they exercise.
    target_compile_options(vkface_engine PRIVATE -fsanitize=fuzzer-no-link)
endif()
