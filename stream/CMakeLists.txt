# Streaming the rig's weights out of the process: OSC over UDP (liblo encodes the messages) in the forms that
# VRCFaceTracking's Babble module and VRChat read, a compact raw UDP packet with its listener, and the output
# shaping (One Euro smoothing, per-shape range remap) that the senders and `vkface run` share. No Vulkan.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(vkface_stream STATIC
    udp_socket.cpp raw_packet.cpp raw_udp.cpp osc_mapping.cpp osc_sender.cpp one_euro.cpp range_remap.cpp)
target_include_directories(vkface_stream PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_stream
    PUBLIC vkface_core vkface_rig
    PRIVATE PkgConfig::LIBLO ZLIB::ZLIB nlohmann_json::nlohmann_json fmt::fmt)
vkface_warnings(vkface_stream)
