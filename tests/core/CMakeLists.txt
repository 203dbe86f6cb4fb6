find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CORE_TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(core_tests SOURCES ${sources}
    LIBS vkface_core_image vkface_core_audio opencv_core opencv_imgcodecs PkgConfig::CORE_TEST_SNDFILE)
