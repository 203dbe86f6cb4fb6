// Feeds arbitrary bytes to the ONNX importer, then to validation and the planner (no device). Any input must
// give a Result, ok or an error with a message; an imported graph must export, and its export must import
// back to a graph that exports to the same bytes.
#include "engine/network_plan.hpp"
#include "engine/onnx.hpp"

#include <cstdint>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace vkface;
    Result<graph::Graph> imported = importOnnx({reinterpret_cast<const std::byte*>(data), size});
    if (!imported) {
        VKFACE_CHECK(!imported.error().message.empty());
        return 0;
    }
    Result<std::vector<std::byte>> exported = exportOnnx(*imported);
    VKFACE_CHECK_MSG(exported.ok(), "an imported graph must export");
    Result<graph::Graph> again = importOnnx(*exported);
    VKFACE_CHECK_MSG(again.ok(), again.ok() ? "" : again.error().message.c_str()); // an export must import
    Result<std::vector<std::byte>> twice = exportOnnx(*again);
    VKFACE_CHECK(twice.ok());
    VKFACE_CHECK_MSG(twice->size() == exported->size() &&
                         std::memcmp(twice->data(), exported->data(), exported->size()) == 0,
                     "export, import, export must reproduce the same bytes");

    graph::Graph& g = *imported;
    Result<void> valid = g.validate();
    if (!valid) {
        VKFACE_CHECK(!valid.error().message.empty());
        return 0;
    }
    for (std::uint32_t batch : {1u, 3u}) {
        Result<plan::Plan> planned = plan::planNetwork(g, batch);
        VKFACE_CHECK(planned.ok() || !planned.error().message.empty());
    }
    return 0;
}
