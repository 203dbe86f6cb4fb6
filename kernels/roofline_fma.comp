#version 460
// Peak multiply-add rate: 8 independent vec4 accumulators (fp32, or f16vec4 when built as
// roofline_fma_f16), ITERATIONS rounds of acc = acc * a + b, no memory traffic but one store per invocation
// so the work is not optimised away. With a = 1 and b = 1 each lane's sum is exactly 8 * 4 * ITERATIONS.
// The rounds stay a loop on purpose: unrolled, lavapipe's compiler folds a chain of multiply-adds on the same
// operands into fewer operations (a kernel like this one, unrolled, reported several times the true rate for
// work it did not do).
// Bindings: 0 output (one float per invocation). Dispatch: any grid; x*64 invocations.
#include "config.h"

#ifdef VKFACE_F16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#define VEC f16vec4
#define SCALAR float16_t
#else
#define VEC vec4
#define SCALAR float
#endif

layout(local_size_x = VKFACE_WG_ROOFLINE) in;
VKFACE_ROOFLINE_FMA_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { RooflineParams p; };

void main() {
    const VEC a = VEC(SCALAR(p.a));
    const VEC b = VEC(SCALAR(p.b));
    VEC acc0 = VEC(0), acc1 = VEC(0), acc2 = VEC(0), acc3 = VEC(0);
    VEC acc4 = VEC(0), acc5 = VEC(0), acc6 = VEC(0), acc7 = VEC(0);
    for (uint i = 0; i < ITERATIONS; ++i) {
        acc0 = fma(acc0, a, b);
        acc1 = fma(acc1, a, b);
        acc2 = fma(acc2, a, b);
        acc3 = fma(acc3, a, b);
        acc4 = fma(acc4, a, b);
        acc5 = fma(acc5, a, b);
        acc6 = fma(acc6, a, b);
        acc7 = fma(acc7, a, b);
    }
    const vec4 sum = vec4(acc0) + vec4(acc1) + vec4(acc2) + vec4(acc3) + vec4(acc4) + vec4(acc5) + vec4(acc6) +
                     vec4(acc7);
    dst[gl_GlobalInvocationID.x] = sum.x + sum.y + sum.z + sum.w;
}
