#include "renderer/weight_csv.hpp"
#include "tests/fuzz/targets.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace vkface::fuzz {

bool loadWeightCsv(Bytes data) {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data.data()), data.size()));
    Result<renderer::WeightCsvReader> reader = renderer::WeightCsvReader::open(in, "labels.csv");
    if (!reader) {
        VKFACE_CHECK(!reader.error().message.empty());
        return false;
    }
    for (;;) {
        Result<std::optional<renderer::WeightFrame>> row = reader->next();
        if (!row) {
            VKFACE_CHECK(!row.error().message.empty());
            return false;
        }
        if (!*row) {
            return true;
        }
        for (float w : (*row)->weights) {
            VKFACE_CHECK_MSG(std::isfinite(w), "a weight the reader returns must be finite");
        }
        VKFACE_CHECK(std::isfinite((*row)->time));
    }
}

} // namespace vkface::fuzz
