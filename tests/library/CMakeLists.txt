# vkface as a library: adoption of an application's device (library_tests), and the installed package used by
# an out-of-tree build of examples/ (install_test.sh, against library_reference: the same frames through the
# face model in this build). The install test needs the whole default build (the vkface program, libvkface),
# so the sanitizer pass, which builds only the test programs, leaves it out, like the bundle's.
vkface_test_binary(library_tests SOURCES adopt_test.cpp onnx_metadata_test.cpp LIBS vkface_api vkface_face onnx_proto)
target_include_directories(library_tests PRIVATE ${PROJECT_SOURCE_DIR}/examples)

add_executable(library_reference library_reference.cpp)
target_link_libraries(library_reference PRIVATE vkface_face vkface_engine fmt::fmt)
vkface_warnings(library_reference)

if(TARGET vkface_shared AND NOT VKFACE_SANITIZE AND NOT VKFACE_FUZZ)
    add_test(NAME library.InstalledPackageExample
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} $<TARGET_FILE:library_reference>)
    set_tests_properties(library.InstalledPackageExample PROPERTIES TIMEOUT 300 ENVIRONMENT "${VKFACE_TEST_ENV}")
endif()
