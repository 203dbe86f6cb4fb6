file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
vkface_test_binary(engine_tests SOURCES ${sources} LIBS onnx) # onnx: the ONNX checker and protobuf messages

# With no Vulkan driver at all, device creation must fail with advice, not crash (a separate process,
# so the loader sees an empty driver list from the start).
add_executable(engine_no_driver_test no_driver/no_driver_main.cpp)
target_link_libraries(engine_no_driver_test PRIVATE vkface_engine GTest::gtest_main)
vkface_warnings(engine_no_driver_test)
add_test(NAME engine.NoDriverInstalled COMMAND engine_no_driver_test)
set_tests_properties(engine.NoDriverInstalled PROPERTIES
    ENVIRONMENT "VK_DRIVER_FILES=/nonexistent/icd.json;VK_ICD_FILENAMES=/nonexistent/icd.json")

# PyTorch's export of a network of the paper's shape, run on the engine.
add_subdirectory(pytorch)
