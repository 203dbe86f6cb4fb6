# The running system behind `vkface run`: sources, the clocks, the face model and renderer on one device,
# the sinks. The synthetic user's source is built when synth/ is (synth/ provides the headset's cameras).
find_package(nlohmann_json REQUIRED)
file(GLOB live_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TARGET vkface_synth)
    list(REMOVE_ITEM live_sources ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_source.cpp)
endif()
if(NOT TARGET vkface_stream)
    list(REMOVE_ITEM live_sources ${CMAKE_CURRENT_SOURCE_DIR}/stream_sinks.cpp)
endif()
add_library(vkface_live STATIC ${live_sources})
target_include_directories(vkface_live PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_live
    PUBLIC vkface_face vkface_renderer vkface_capture vkface_rig Threads::Threads
    PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET vkface_synth)
    target_link_libraries(vkface_live PUBLIC vkface_synth)
    target_compile_definitions(vkface_live PUBLIC VKFACE_LIVE_SYNTH=1)
endif()
if(TARGET vkface_stream)
    target_link_libraries(vkface_live PUBLIC vkface_stream)
    target_compile_definitions(vkface_live PUBLIC VKFACE_LIVE_STREAM=1)
endif()
vkface_warnings(vkface_live)
