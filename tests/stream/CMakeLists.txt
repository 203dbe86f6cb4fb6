# The streamers' tests. osc_test runs liblo's oscdump (Debian liblo-tools), an OSC receiver nobody here
# wrote. view_listen_test runs the vkface program itself (`vkface view --listen`), so its binary depends on it.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/view_listen_test.cpp)
find_program(VKFACE_OSCDUMP oscdump REQUIRED)
find_package(ZLIB REQUIRED)
vkface_test_binary(stream_tests SOURCES ${sources} LIBS vkface_stream ZLIB::ZLIB
    ENVIRONMENT VKFACE_OSCDUMP=${VKFACE_OSCDUMP})

if(TARGET vkface)
    vkface_test_binary(stream_view_tests SOURCES view_listen_test.cpp LIBS vkface_stream vkface_renderer ZLIB::ZLIB)
    target_compile_definitions(stream_view_tests PRIVATE VKFACE_PROGRAM="$<TARGET_FILE:vkface>")
    add_dependencies(stream_view_tests vkface)
endif()
