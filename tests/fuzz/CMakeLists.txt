# libFuzzer targets, built only with VKFACE_FUZZ (the `fuzz` preset: clang, ASan and UBSan). Their crashers and
# a few seeds are kept in tests/engine/onnx_corpus/, which a test in the normal suite replays.
#   cmake --preset fuzz && cmake --build --preset fuzz --target onnx_fuzz
#   mkdir -p fuzz-out/onnx fuzz-out/artifacts
#   build-fuzz/tests/fuzz/onnx_fuzz -max_total_time=600 -max_len=8192 -dict=tests/fuzz/onnx.dict \
#       -artifact_prefix=fuzz-out/artifacts/ fuzz-out/onnx tests/engine/onnx_corpus
# fuzz-out/onnx collects the growing corpus (ignored by git); copy a crasher into tests/engine/onnx_corpus
# once it is fixed.
if(NOT VKFACE_FUZZ)
    return()
endif()
add_executable(onnx_fuzz onnx_fuzz.cpp)
target_link_libraries(onnx_fuzz PRIVATE vkface_engine)
target_compile_options(onnx_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(onnx_fuzz PRIVATE -fsanitize=fuzzer)
vkface_warnings(onnx_fuzz)

# The raw weights packet's decoder and filter; seeds and findings in tests/stream/raw_packet_corpus/.
#   build-fuzz/tests/fuzz/raw_packet_fuzz -max_total_time=300 -max_len=600 -dict=tests/fuzz/raw_packet.dict \
#       -artifact_prefix=fuzz-out/artifacts/ fuzz-out/raw tests/stream/raw_packet_corpus
if(TARGET vkface_stream)
    add_executable(raw_packet_fuzz raw_packet_fuzz.cpp)
    target_link_libraries(raw_packet_fuzz PRIVATE vkface_stream)
    target_compile_options(raw_packet_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(raw_packet_fuzz PRIVATE -fsanitize=fuzzer)
    vkface_warnings(raw_packet_fuzz)
endif()
