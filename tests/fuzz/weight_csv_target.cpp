// The label CSV as `vkface render --weights` and every other reader of the format read it (rig/labels.hpp).
#include "rig/labels.hpp"
#include "tests/fuzz/targets.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace vkface::fuzz {

bool loadWeightCsv(Bytes data) {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data.data()), data.size()));
    Result<rig::LabelReader> reader = rig::LabelReader::open(in, "labels.csv");
    if (!reader) {
        VKFACE_CHECK(!reader.error().message.empty());
        return false;
    }
    for (;;) {
        Result<std::optional<rig::LabelRow>> row = reader->next();
        if (!row) {
            VKFACE_CHECK(!row.error().message.empty());
            return false;
        }
        if (!*row) {
            return true;
        }
        for (float w : reader->rigWeights(**row)) {
            VKFACE_CHECK_MSG(std::isfinite(w) && w >= 0.0f && w <= 1.0f, "a weight the reader returns is in [0, 1]");
        }
        VKFACE_CHECK(std::isfinite((*row)->time));
    }
}

} // namespace vkface::fuzz
