# The Vulkan compute engine: device context, memory, pipelines, recording, and one host op per kernel.
file(GLOB engine_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/ops/*.cpp)
add_library(vkface_engine STATIC ${engine_sources})
target_include_directories(vkface_engine PUBLIC ${PROJECT_SOURCE_DIR})
find_package(SPIRV-Tools REQUIRED)
target_link_libraries(vkface_engine
    PUBLIC vkface_core vkface_volk vkface_kernels fmt::fmt Threads::Threads
    PRIVATE SPIRV-Tools-static)
target_include_directories(vkface_engine SYSTEM PRIVATE /usr/include/glm)
vkface_warnings(vkface_engine)
