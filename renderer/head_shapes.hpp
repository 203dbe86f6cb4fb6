// The muscle controls (head_model.hpp) that make each of the rig's shapes on the reference head.
#pragma once

#include "renderer/head_model.hpp"

#include <cstddef>

namespace vkface::renderer::head {

// The controls of rig shape `rigIndex` (rig/rig.hpp order) at weight 1.
Controls shapeControls(std::size_t rigIndex);

} // namespace vkface::renderer::head
