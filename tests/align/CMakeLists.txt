find_package(PkgConfig REQUIRED)
pkg_check_modules(ALIGN_TEST_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
set(align_test_support speech_conditions.cpp)
set(align_test_libs vkface_align PkgConfig::ALIGN_TEST_SNDFILE opencv_core opencv_imgcodecs fmt::fmt)

file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(align_tests SOURCES ${sources} ${align_test_support} LIBS ${align_test_libs})
target_include_directories(align_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The full accuracy study (about a minute): every case carries the `slow` label.
vkface_test_binary(align_slow_tests SOURCES slow/full_set_test.cpp ${align_test_support} LIBS ${align_test_libs}
    SLOW "*")
