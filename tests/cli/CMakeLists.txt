# The vkface program as a user runs it: exit statuses, messages that name the flag or the file, and existing
# outputs left as they were when a command fails. The sanitizer pass builds only the test programs, not the
# program these run, so it leaves them out.
if(VKFACE_SANITIZE OR NOT TARGET vkface)
    return()
endif()
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(cli_tests SOURCES ${sources} program.cpp)
target_compile_definitions(cli_tests PRIVATE VKFACE_PROGRAM="$<TARGET_FILE:vkface>")
add_dependencies(cli_tests vkface)
target_compile_definitions(cli_tests PRIVATE VKFACE_TEST_VERSION="${PROJECT_VERSION}")
