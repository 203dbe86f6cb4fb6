find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(core_tests SOURCES ${sources} LIBS vkface_core_image opencv_core opencv_imgcodecs)
