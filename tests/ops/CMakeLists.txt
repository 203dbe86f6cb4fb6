file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
vkface_test_binary(ops_tests SOURCES ${sources} LIBS opencv_core opencv_imgproc)
