# Camera and IMU drivers, the orientation filter, recording and replay. No Vulkan: the frames it delivers are
# plain host memory that the pipeline uploads.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json REQUIRED)
find_package(glm REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VKFACE_CAPTURE_DEPS REQUIRED IMPORTED_TARGET libv4l2 hidapi-hidraw alsa zlib libzstd sndfile)

file(GLOB capture_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vkface_capture STATIC ${capture_sources})
target_include_directories(vkface_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vkface_capture SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vkface_capture
    PUBLIC vkface_core vkface_core_audio vkface_rig nlohmann_json::nlohmann_json glm::glm Threads::Threads
    PRIVATE vkface_core_image ${OpenCV_LIBS} PkgConfig::VKFACE_CAPTURE_DEPS fmt::fmt)
vkface_warnings(vkface_capture)
