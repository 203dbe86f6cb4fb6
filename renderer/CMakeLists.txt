# The blendshape renderer on the engine's device: avatars (the procedural reference head, glTF files), the
# deform passes (compute) and the raster pipeline, offscreen images and video, and a window.
file(GLOB shader_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.comp
     ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.frag)
file(GLOB shader_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl)
vkface_embed_shaders(
    TARGET vkface_renderer_shaders
    NAMESPACE vkface::renderer::shaders
    SOURCES ${shader_sources}
    INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/shaders
    DEPENDS ${shader_headers})

find_package(glm REQUIRED)
find_package(glfw3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)

file(GLOB renderer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vkface_renderer STATIC ${renderer_sources})
target_include_directories(vkface_renderer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_renderer
    PUBLIC vkface_engine vkface_rig glm::glm
    PRIVATE vkface_core_image vkface_renderer_shaders TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json glfw
            opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
# Vulkan's depth range is [0, 1]; GLM's projections must agree.
target_compile_definitions(vkface_renderer PUBLIC GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_RADIANS)
vkface_warnings(vkface_renderer)
