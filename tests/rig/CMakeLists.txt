file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(rig_tests SOURCES ${sources} LIBS vkface_rig)
