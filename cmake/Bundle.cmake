# The GPU bundle's programs (scripts/make-bundle.sh puts them in one folder with scripts/gpu-check.sh): the
# vkface command and the kernel test programs, linked again from this build's own objects, without OpenCV, and
# needing nothing but glibc 2.34 and libgcc_s (which every glibc system has), so that they run on a machine with
# an NVIDIA driver and nothing else: libstdc++ static; fmt, TinyGLTF, the ONNX messages and protobuf from static
# archives (Debian ships the first three as shared libraries only: they are compiled here, small); two newer
# glibc symbols sent to older ones (bundle/glibc_compat.c). The Vulkan loader is loaded at run time (volk), so
# the bundle brings one. Objects are reused, not compiled again, except the few that differ: tools/lib's OpenCV
# peer (tools/lib/without_opencv/) and preprocess_test.cpp without its OpenCV case.
option(VKFACE_BUNDLE "Build the GPU bundle's programs (cmake/Bundle.cmake)" ON)
if(NOT VKFACE_BUNDLE OR NOT VKFACE_BUILD_TESTS OR VKFACE_SANITIZE OR VKFACE_FUZZ)
    return()
endif()
foreach(needed vkface vkface_face vkface_renderer ops_tests engine_tests face_tests)
    if(NOT TARGET ${needed})
        message(STATUS "GPU bundle: off (${needed} is not in this build)")
        return()
    endif()
endforeach()

set(bundle_dir ${CMAKE_BINARY_DIR}/bundle-build)

# fmt and TinyGLTF (with stb) from their headers.
add_library(vkface_bundle_fmt STATIC ${CMAKE_CURRENT_LIST_DIR}/bundle/fmt_library.cpp)
add_library(vkface_bundle_tinygltf STATIC ${CMAKE_CURRENT_LIST_DIR}/bundle/tinygltf_library.cpp)
target_include_directories(vkface_bundle_tinygltf SYSTEM PRIVATE /usr/include/stb)
target_compile_options(vkface_bundle_tinygltf PRIVATE -w) # third-party code, as Debian ships it

# The ONNX messages, generated again from Debian's onnx.proto (checked against the installed header).
find_program(VKFACE_PROTOC protoc REQUIRED)
find_library(VKFACE_PROTOBUF_STATIC libprotobuf.a REQUIRED)
find_library(VKFACE_ZLIB_STATIC libz.a REQUIRED)
find_library(VKFACE_GMOCK_STATIC libgmock.a REQUIRED)
find_library(VKFACE_SPIRV_TOOLS_STATIC libSPIRV-Tools.a REQUIRED) # engine/'s imported target is not seen here
set(onnx_gen ${bundle_dir}/onnx)
add_custom_command(
    OUTPUT ${onnx_gen}/gen/onnx/onnx-ml.pb.cc ${onnx_gen}/gen/onnx/onnx-ml.pb.h
    COMMAND ${CMAKE_COMMAND} -D PROTOC=${VKFACE_PROTOC} -D SOURCE=/usr/include/onnx/onnx.proto
            -D INSTALLED=/usr/include/onnx/onnx-ml.pb.h -D OUT=${onnx_gen} -P ${CMAKE_CURRENT_LIST_DIR}/bundle/OnnxProto.cmake
    DEPENDS /usr/include/onnx/onnx.proto /usr/include/onnx/onnx-ml.pb.h ${CMAKE_CURRENT_LIST_DIR}/bundle/OnnxProto.cmake
    COMMENT "GPU bundle: the ONNX messages for static linking"
    VERBATIM)
add_library(vkface_bundle_onnx_proto STATIC ${onnx_gen}/gen/onnx/onnx-ml.pb.cc)
target_include_directories(vkface_bundle_onnx_proto PRIVATE ${onnx_gen}/gen)
target_compile_definitions(vkface_bundle_onnx_proto PRIVATE ONNX_API= ONNX_ML=1 ONNX_NAMESPACE=onnx)
target_compile_options(vkface_bundle_onnx_proto PRIVATE -w) # generated code

# tools/lib without the OpenCV peer; the test support without the OpenCV reference.
add_library(vkface_bundle_tools STATIC
    "$<FILTER:$<TARGET_OBJECTS:vkface_tools>,EXCLUDE,/opencv_dnn[.]cpp[.]o$>"
    ${PROJECT_SOURCE_DIR}/tools/lib/without_opencv/opencv_dnn.cpp)
target_link_libraries(vkface_bundle_tools PRIVATE vkface_engine)
vkface_warnings(vkface_bundle_tools)
set_target_properties(vkface_bundle_tools PROPERTIES DISABLE_PRECOMPILE_HEADERS ON) # one small file
add_library(vkface_bundle_test_support STATIC
    "$<FILTER:$<TARGET_OBJECTS:vkface_test_support>,EXCLUDE,/opencv_reference[.]cpp[.]o$>")
set_target_properties(vkface_bundle_test_support PROPERTIES LINKER_LANGUAGE CXX)

# preprocess_test.cpp without its OpenCV case (VKFACE_WITHOUT_OPENCV).
add_library(vkface_bundle_preprocess_test OBJECT ${PROJECT_SOURCE_DIR}/tests/ops/preprocess_test.cpp)
target_link_libraries(vkface_bundle_preprocess_test PRIVATE vkface_test_support GTest::gtest)
target_compile_definitions(vkface_bundle_preprocess_test PRIVATE VKFACE_WITHOUT_OPENCV)
vkface_warnings(vkface_bundle_preprocess_test)
set_target_properties(vkface_bundle_preprocess_test PROPERTIES DISABLE_PRECOMPILE_HEADERS ON) # one file

# What keeps the programs within glibc 2.34 (cmake/bundle/glibc_compat.c).
add_library(vkface_bundle_glibc_compat OBJECT ${CMAKE_CURRENT_LIST_DIR}/bundle/glibc_compat.c)

# The renderer without its window (GLFW): render-bench draws offscreen.
add_library(vkface_bundle_renderer STATIC
    "$<FILTER:$<TARGET_OBJECTS:vkface_renderer>,EXCLUDE,/window[.]cpp[.]o$>")
set_target_properties(vkface_bundle_renderer PROPERTIES LINKER_LANGUAGE CXX)

# Static archives, each program's in one group so their order does not matter. Each program gets only the
# archives it uses: an archive's object can otherwise be pulled in for one of the C++ library's template
# instances that it happens to hold, and bring its own dependencies along (the window, GLFW).
set(bundle_engine vkface_bundle_tools vkface_graph_reference vkface_engine vkface_kernels vkface_core vkface_volk
                  vkface_bundle_fmt vkface_bundle_onnx_proto)
set(bundle_face vkface_face vkface_rig ${bundle_engine})
set(bundle_cli vkface_bundle_renderer vkface_renderer_shaders vkface_core_image vkface_bundle_tinygltf ${bundle_face})

#   vkface_bundle_program(name FROM target ARCHIVES targets... OBJECTS genex... [TEST]): FROM is the target
#   whose objects it reuses.
function(vkface_bundle_program name)
    cmake_parse_arguments(ARG "TEST" "FROM" "ARCHIVES;OBJECTS" ${ARGN})
    set(archives ${ARG_ARCHIVES})
    set(first)
    if(ARG_TEST)
        list(PREPEND archives vkface_bundle_test_support)
        # GoogleTest ahead of the group, with the C++ library right after it, for the same reason.
        set(first $<TARGET_FILE:GTest::gtest_main> ${VKFACE_GMOCK_STATIC} $<TARGET_FILE:GTest::gtest>
                  -Wl,-Bstatic -lstdc++ -Wl,-Bdynamic)
    endif()
    set(files)
    foreach(a IN LISTS archives)
        list(APPEND files $<TARGET_FILE:${a}>)
    endforeach()
    add_executable(${name} ${ARG_OBJECTS} $<TARGET_OBJECTS:vkface_bundle_glibc_compat>)
    add_dependencies(${name} ${archives} ${ARG_FROM})
    set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX RUNTIME_OUTPUT_DIRECTORY ${bundle_dir}/bin)
    # libgcc_s stays shared: every glibc system has it, and the static unwinder of Debian 12's GCC needs glibc
    # 2.35 (_dl_find_object).
    target_link_options(${name} PRIVATE -static-libstdc++ -Wl,--as-needed -Wl,--wrap=hypotf,--wrap=arc4random)
    target_link_libraries(${name} PRIVATE ${first} -Wl,--start-group ${files} ${VKFACE_SPIRV_TOOLS_STATIC}
                                          ${VKFACE_PROTOBUF_STATIC} ${VKFACE_ZLIB_STATIC} -Wl,--end-group
                                          ${CMAKE_DL_LIBS} Threads::Threads m)
endfunction()

# vkface with the commands the GPU check runs (devices, bench, model, render-bench, train-bench: the training
# step needs the engine's training ops and face/'s configurations, not train/'s datasets).
vkface_bundle_program(vkface_bundle_cli FROM vkface ARCHIVES ${bundle_cli} OBJECTS
    "$<FILTER:$<TARGET_OBJECTS:vkface>,INCLUDE,/(main|commands|devices|bench|model|render_bench|train_bench)[.]cpp[.]o$>")
set_target_properties(vkface_bundle_cli PROPERTIES OUTPUT_NAME vkface)
# The kernel tests (tests/ops), the engine's (device, graphs, profiler, tuning: not the ONNX files, which need
# Debian's ONNX checker and OpenCV) and the networks' (not the OpenCV comparison).
vkface_bundle_program(ops_tests_bundle TEST FROM ops_tests ARCHIVES ${bundle_engine} OBJECTS
    "$<FILTER:$<TARGET_OBJECTS:ops_tests>,EXCLUDE,/preprocess_test[.]cpp[.]o$>"
    $<TARGET_OBJECTS:vkface_bundle_preprocess_test>)
set_target_properties(ops_tests_bundle PROPERTIES OUTPUT_NAME ops_tests)
vkface_bundle_program(engine_tests_bundle TEST FROM engine_tests ARCHIVES ${bundle_engine} OBJECTS
    "$<FILTER:$<TARGET_OBJECTS:engine_tests>,EXCLUDE,/onnx[a-z_]*_test[.]cpp[.]o$>")
set_target_properties(engine_tests_bundle PROPERTIES OUTPUT_NAME engine_tests)
vkface_bundle_program(face_tests_bundle TEST FROM face_tests ARCHIVES ${bundle_face} OBJECTS
    "$<FILTER:$<TARGET_OBJECTS:face_tests>,EXCLUDE,/opencv_test[.]cpp[.]o$>")
set_target_properties(face_tests_bundle PROPERTIES OUTPUT_NAME face_tests)

# The folder itself: `cmake --build --preset default --target gpu_bundle` (docs/DEVELOPING.md).
add_custom_target(gpu_bundle
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/make-bundle.sh ${bundle_dir}/bin ${CMAKE_BINARY_DIR}/gpu-bundle
    DEPENDS vkface_bundle_cli ops_tests_bundle engine_tests_bundle face_tests_bundle
    COMMENT "GPU bundle: ${CMAKE_BINARY_DIR}/gpu-bundle"
    VERBATIM)
set(VKFACE_BUNDLE_PROGRAMS vkface_bundle_cli ops_tests_bundle engine_tests_bundle face_tests_bundle
    CACHE INTERNAL "The GPU bundle's programs")

# The bundle on lavapipe in a clean environment (tests/bundle/bundle_test.sh).
add_test(NAME bundle.GpuCheckOnLavapipe COMMAND ${PROJECT_SOURCE_DIR}/tests/bundle/bundle_test.sh ${bundle_dir}/bin)
set_tests_properties(bundle.GpuCheckOnLavapipe PROPERTIES TIMEOUT 900)
