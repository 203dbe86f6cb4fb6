#include "live/thread_priority.hpp"

#include <cerrno>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace vkface::live {

void lowerThreadPriority(int steps) {
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    errno = 0;
    const int now = ::getpriority(PRIO_PROCESS, tid);
    if (errno != 0) {
        return;
    }
    (void)::setpriority(PRIO_PROCESS, tid, now + steps);
}

void nameThread(const char* name) {
    (void)::pthread_setname_np(::pthread_self(), name);
}

} // namespace vkface::live
