// One libFuzzer program per entry point of targets.hpp; VKFACE_FUZZ_ENTRY names it (tests/fuzz/CMakeLists.txt).
#include "tests/fuzz/targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    vkface::fuzz::VKFACE_FUZZ_ENTRY({data, size});
    return 0;
}
