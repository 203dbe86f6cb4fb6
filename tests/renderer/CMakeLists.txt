# The renderer's tests. renderer_tests runs on the shared test device (validation on). The window test needs
# a display: ctest starts it under xvfb-run, which gives it a virtual X server of its own.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
find_package(OpenCV REQUIRED COMPONENTS core videoio)
vkface_test_binary(renderer_tests SOURCES ${sources} renderer_fixture.cpp LIBS vkface_renderer opencv_videoio)

find_program(XVFB_RUN xvfb-run REQUIRED)
add_executable(renderer_window_tests window/window_test.cpp renderer_fixture.cpp)
target_link_libraries(renderer_window_tests PRIVATE vkface_test_support vkface_renderer GTest::gtest_main)
vkface_warnings(renderer_window_tests)
add_test(NAME renderer.Window.ShowsResizesAndClosesCleanly
         COMMAND ${XVFB_RUN} -a -s "-screen 0 1024x768x24" $<TARGET_FILE:renderer_window_tests>)
set_tests_properties(renderer.Window.ShowsResizesAndClosesCleanly PROPERTIES
    ENVIRONMENT "${VKFACE_TEST_ENV}" WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TIMEOUT 120)
