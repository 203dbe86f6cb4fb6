# Tests mirror the module folders: tests/<module>/ holds that module's tests, with a CMakeLists.txt that
# calls vkface_test_binary. ctest runs every test case in its own process (gtest_discover_tests), so one
# crash fails one test and the summary counts cases (the sanitizer build: one process per suite, below).
# support/{graph_reference,cpu_reference,reference}.cpp are the library vkface_graph_reference (tools/), which
# the bench uses too; it comes with vkface_tools.
add_library(vkface_test_support STATIC
    support/device_fixture.cpp support/ops_harness.cpp support/graph_builder.cpp support/opencv_reference.cpp
    support/temp_dir.cpp)
target_include_directories(vkface_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_test_support PUBLIC vkface_engine vkface_tools GTest::gtest GTest::gmock)
vkface_warnings(vkface_test_support)
vkface_precompile(vkface_test_support <gtest/gtest.h>)

# Tests run with the pipeline cache under the build folder, so they never touch a user's cache.
set(VKFACE_TEST_ENV "VKFACE_TEST_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache")

# VKFACE_TESTS_PER_SUITE (the sanitizer preset) registers one ctest entry per gtest suite instead of one per
# case (cmake/GTestSuites.cmake): there, starting each case's process costs more than most cases.
option(VKFACE_TESTS_PER_SUITE "Register each gtest suite, not each case, as one ctest test" OFF)

#   vkface_test_binary(name SOURCES files... [LIBS libs...] [ENVIRONMENT VAR=value...] [SLOW pattern])
# Test cases matching the gtest filter SLOW get the label `slow`, which the sanitizer pass leaves out.
function(vkface_test_binary name)
    cmake_parse_arguments(ARG "" "SLOW" "SOURCES;LIBS;ENVIRONMENT" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE vkface_test_support GTest::gtest_main ${ARG_LIBS})
    vkface_warnings(${name})
    vkface_precompile(${name} <gtest/gtest.h>)
    set(environment ${VKFACE_TEST_ENV} ${ARG_ENVIRONMENT})
    if(VKFACE_TESTS_PER_SUITE)
        set(test_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_suites.cmake)
        string(REPLACE ";" "$<SEMICOLON>" environment "${environment}")
        add_custom_command(TARGET ${name} POST_BUILD
            COMMAND ${CMAKE_COMMAND} -D TEST_EXECUTABLE=$<TARGET_FILE:${name}> -D TEST_FILE=${test_file}
                -D TEST_WORKING_DIR=${PROJECT_SOURCE_DIR} "-DTEST_ENVIRONMENT=${environment}"
                "-DTEST_SLOW=${ARG_SLOW}" -P ${PROJECT_SOURCE_DIR}/cmake/GTestSuites.cmake
            VERBATIM)
        set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${test_file})
        return()
    endif()
    # gtest_discover_tests flattens its PROPERTIES list, so the variables' separators must be escaped.
    string(REPLACE ";" "\\;" environment "${environment}")
    set(fast_filter "*")
    if(ARG_SLOW)
        set(fast_filter "-${ARG_SLOW}")
        gtest_discover_tests(${name}
            WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
            TEST_FILTER "${ARG_SLOW}"
            PROPERTIES ENVIRONMENT "${environment}" LABELS slow
            DISCOVERY_TIMEOUT 60
            NO_PRETTY_VALUES)
    endif()
    gtest_discover_tests(${name}
        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
        TEST_FILTER "${fast_filter}"
        PROPERTIES ENVIRONMENT "${environment}"
        DISCOVERY_TIMEOUT 60
        NO_PRETTY_VALUES)
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
    get_filename_component(module ${dir} NAME)
    if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT module IN_LIST VKFACE_SKIP_MODULES)
        add_subdirectory(${dir})
    endif()
endforeach()

# vkface_tests: every test program, for a build that runs the suite without building the tools (CI's
# sanitizer pass, scripts/test.sh).
add_custom_target(vkface_tests)
function(vkface_collect_tests dir)
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(target IN LISTS targets)
        get_target_property(type ${target} TYPE)
        if(type STREQUAL "EXECUTABLE")
            add_dependencies(vkface_tests ${target})
        endif()
    endforeach()
    get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(subdir IN LISTS subdirs)
        vkface_collect_tests(${subdir})
    endforeach()
endfunction()
vkface_collect_tests(${CMAKE_CURRENT_SOURCE_DIR})

# The house style: every tracked C++ file formatted with the committed .clang-format.
find_program(VKFACE_CLANG_FORMAT clang-format)
if(VKFACE_CLANG_FORMAT)
    add_test(NAME style.ClangFormat COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
    # The same check in every build: the sanitizer pass of scripts/test.sh skips it.
    set_tests_properties(style.ClangFormat PROPERTIES LABELS style)
endif()
