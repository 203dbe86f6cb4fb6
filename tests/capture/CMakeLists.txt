find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VKFACE_CAPTURE_TEST_DEPS REQUIRED IMPORTED_TARGET sndfile)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vkface_test_binary(capture_tests SOURCES ${sources}
    LIBS vkface_capture vkface_kernels ${OpenCV_LIBS} PkgConfig::VKFACE_CAPTURE_TEST_DEPS)
target_include_directories(capture_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
