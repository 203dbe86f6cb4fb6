# The face: the paper's networks built on the engine, the frame history on the device and the gated model
# that turns camera frames into the rig's weights. Uses engine/ and rig/.
find_package(nlohmann_json REQUIRED)
file(GLOB face_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vkface_face STATIC ${face_sources})
target_include_directories(vkface_face PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_face PUBLIC vkface_engine vkface_rig PRIVATE nlohmann_json::nlohmann_json)
vkface_warnings(vkface_face)
