# PyTorch as a reference: engine.PyTorchExport runs export_face_net.py (Debian's python3-torch) into the build
# folder, as a fixture; pytorch_tests then imports that model and compares the engine's outputs with PyTorch's.
# Debian's torch is installed for the system interpreter, so that one is preferred over any other python3.
find_program(VKFACE_TORCH_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(VKFACE_TORCH_PYTHON python3 REQUIRED)
execute_process(COMMAND ${VKFACE_TORCH_PYTHON} -c "import torch" RESULT_VARIABLE torch_missing OUTPUT_QUIET
                ERROR_QUIET)
if(torch_missing)
    message(FATAL_ERROR "${VKFACE_TORCH_PYTHON} cannot import torch: install python3-torch (scripts/setup.sh)")
endif()

set(export_dir ${CMAKE_CURRENT_BINARY_DIR}/face_net)
add_test(NAME engine.PyTorchExport
         COMMAND ${VKFACE_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/export_face_net.py ${export_dir})
set_tests_properties(engine.PyTorchExport PROPERTIES FIXTURES_SETUP pytorch_face_net TIMEOUT 120)

add_executable(pytorch_tests pytorch_test.cpp)
target_link_libraries(pytorch_tests PRIVATE vkface_test_support GTest::gtest_main)
target_compile_definitions(pytorch_tests PRIVATE VKFACE_PYTORCH_EXPORT="${export_dir}")
vkface_warnings(pytorch_tests)
gtest_discover_tests(pytorch_tests
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES ENVIRONMENT "${VKFACE_TEST_ENV}" FIXTURES_REQUIRED pytorch_face_net
    DISCOVERY_TIMEOUT 60
    NO_PRETTY_VALUES)
