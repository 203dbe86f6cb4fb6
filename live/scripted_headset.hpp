// A headset that exists only in memory: scripted V4L2 cameras (capture/scripted_v4l2.hpp) as the mouth
// camera (640x480 YUYV at 30 fps) and the eye camera (320x240 GREY at 60 fps), each pacing its frames at its
// rate, read through the real camera code. For the benchmark (`vkface run --scripted-cameras`): the cameras'
// timing, decoding and threads are the production ones, without hardware.
#pragma once

#include "live/sources.hpp"

namespace vkface::live {

Result<LiveSources> openScriptedHeadset();

} // namespace vkface::live
