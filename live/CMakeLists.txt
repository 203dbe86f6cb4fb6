# The running system behind `vkface run`: sources, the clocks, the face model and renderer on one device,
# the sinks. The synthetic user's source needs synth/ and the network outputs stream/; a build that leaves
# either out (VKFACE_SKIP_MODULES) gets a clear error from the command instead.
find_package(nlohmann_json REQUIRED)
find_package(glfw3 REQUIRED)
file(GLOB live_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM live_sources ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_source.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_unavailable.cpp ${CMAKE_CURRENT_SOURCE_DIR}/stream_sinks.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream_unavailable.cpp)
set(optional_libs)
if(TARGET vkface_synth AND EXISTS ${PROJECT_SOURCE_DIR}/synth/headset.cpp)
    list(APPEND live_sources ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_source.cpp)
    list(APPEND optional_libs vkface_synth)
else()
    list(APPEND live_sources ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_unavailable.cpp)
endif()
if(TARGET vkface_stream)
    list(APPEND live_sources ${CMAKE_CURRENT_SOURCE_DIR}/stream_sinks.cpp)
    list(APPEND optional_libs vkface_stream)
else()
    list(APPEND live_sources ${CMAKE_CURRENT_SOURCE_DIR}/stream_unavailable.cpp)
endif()
add_library(vkface_live STATIC ${live_sources})
target_include_directories(vkface_live PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_live
    PUBLIC vkface_face vkface_renderer vkface_capture vkface_rig Threads::Threads
    PRIVATE ${optional_libs} nlohmann_json::nlohmann_json fmt::fmt glfw)
vkface_warnings(vkface_live)
