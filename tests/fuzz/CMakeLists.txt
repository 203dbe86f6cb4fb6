# Fuzz targets. Their entry points (targets.hpp) are built in every build: corpus_test.cpp replays each
# target's kept inputs through them in the normal suite (which is what CI runs). The libFuzzer programs are
# built only with VKFACE_FUZZ (the `fuzz` preset: clang, ASan, UBSan, coverage in every library); how to run
# each is in docs/DEVELOPING.md ("Fuzzing"). A fuzzer's growing corpus goes to fuzz-out/ (ignored by git);
# an input that found a failure is copied into the target's corpus folder once it is fixed.
# One library per target, so a target builds with only the module it reads.
foreach(target IN ITEMS gltf:vkface_renderer weight_csv:vkface_rig audio:vkface_align session:vkface_capture
        dataset:vkface_synth)
    string(REPLACE ":" ";" target "${target}")
    list(GET target 0 name)
    list(GET target 1 module)
    add_library(vkface_fuzz_${name} STATIC ${name}_target.cpp targets.cpp)
    target_include_directories(vkface_fuzz_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(vkface_fuzz_${name} PUBLIC ${module})
    vkface_warnings(vkface_fuzz_${name})
endforeach()

vkface_test_binary(fuzz_corpus_tests SOURCES corpus_test.cpp
    LIBS vkface_fuzz_gltf vkface_fuzz_weight_csv vkface_fuzz_audio vkface_fuzz_session vkface_fuzz_dataset
         vkface_face vkface_stream)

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
    find_package(ZLIB REQUIRED)
    add_executable(raw_packet_fuzz raw_packet_fuzz.cpp)
    target_link_libraries(raw_packet_fuzz PRIVATE vkface_stream ZLIB::ZLIB)
    target_compile_options(raw_packet_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(raw_packet_fuzz PRIVATE -fsanitize=fuzzer)
    vkface_warnings(raw_packet_fuzz)
endif()

foreach(target IN ITEMS gltf:loadGltf weight_csv:loadWeightCsv audio:loadAudio session:loadSession
        dataset:loadDataset)
    string(REPLACE ":" ";" target "${target}")
    list(GET target 0 name)
    list(GET target 1 entry)
    add_executable(${name}_fuzz fuzz_main.cpp)
    target_compile_definitions(${name}_fuzz PRIVATE VKFACE_FUZZ_ENTRY=${entry})
    target_link_libraries(${name}_fuzz PRIVATE vkface_fuzz_${name})
    target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    vkface_warnings(${name}_fuzz)
endforeach()
