# The public API (include/vkface/, installed) over the face model: an adopted device, the face tracker, the
# weights' names and buffer. It and the modules it uses make libvkface (cmake/Library.cmake).
add_library(vkface_api STATIC vkface.cpp)
target_include_directories(vkface_api PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(vkface_api PUBLIC Vulkan::Headers PRIVATE vkface_face vkface_engine vkface_rig fmt::fmt)
# The version lives in one place: the project() line of the root CMakeLists.txt.
target_compile_definitions(vkface_api PRIVATE VKFACE_VERSION="${PROJECT_VERSION}")
vkface_warnings(vkface_api)
