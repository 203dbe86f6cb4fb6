# The streamers' tests. osc_test runs liblo's oscdump (Debian liblo-tools), an OSC receiver nobody here
# wrote.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
find_program(VKFACE_OSCDUMP oscdump REQUIRED)
find_package(ZLIB REQUIRED)
vkface_test_binary(stream_tests SOURCES ${sources} LIBS vkface_stream ZLIB::ZLIB
    ENVIRONMENT VKFACE_OSCDUMP=${VKFACE_OSCDUMP})

