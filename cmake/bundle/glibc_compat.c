/* The GPU bundle's programs are linked on Debian 12 (glibc 2.36) but must run on glibc 2.34 (make-bundle.sh
 * checks). Two references would need newer versions; the link (-Wl,--wrap, cmake/Bundle.cmake) sends them here:
 * hypotf to its glibc 2.2.5 version (2.35 added a faster one with the same results), and arc4random (2.36,
 * used by libstdc++'s std::random_device) to the kernel's getrandom (glibc 2.25). */
#include <stdint.h>
#include <sys/random.h>
#include <sys/types.h>

__asm__(".symver vkface_hypotf_2_2_5, hypotf@GLIBC_2.2.5");
float vkface_hypotf_2_2_5(float x, float y);

float __wrap_hypotf(float x, float y);
float __wrap_hypotf(float x, float y) {
    return vkface_hypotf_2_2_5(x, y);
}

uint32_t __wrap_arc4random(void);
uint32_t __wrap_arc4random(void) {
    uint32_t v;
    while (getrandom(&v, sizeof v, 0) != (ssize_t)sizeof v) {
        /* interrupted before any bytes came: ask again */
    }
    return v;
}
