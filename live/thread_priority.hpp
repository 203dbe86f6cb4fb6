// Lower CPU priority for the calling thread: work that must not take the cores from inference when the
// machine is short of them (the video's composing and encoding), in the order the issue asks: inference first.
#pragma once

namespace vkface::live {

// Raises the calling thread's nice value by `steps` (Linux: a thread's own priority). Lowering is always
// allowed; on failure the thread keeps its priority, which costs only speed.
void lowerThreadPriority(int steps);

// Names the calling thread (Linux shows 15 characters), so that `top -H` and /proc/<pid>/task tell the pipeline's
// threads from the device driver's.
void nameThread(const char* name);

} // namespace vkface::live
