# Every kernel is kernels/<name>.comp; the build finds them by globbing, compiles each with glslc (warnings as
# errors), validates it with spirv-val and embeds it. Kernels whose arithmetic has an fp16 form are built a
# second time with VKFACE_F16 defined, as <name>_f16 (only the roofline's peak-rate kernel: network kernels
# compute in fp32 and take their weight storage as a specialization constant).
set(VKFACE_FP16_KERNELS roofline_fma)
# Kernels that use subgroup arithmetic when the device has it, and are built without it as <name>_plain.
set(VKFACE_PLAIN_KERNELS fully_connected)

file(GLOB kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.comp)
file(GLOB kernel_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)

vkface_embed_shaders(
    TARGET vkface_kernels
    NAMESPACE vkface::kernels
    SOURCES ${kernel_sources}
    F16_VARIANTS ${VKFACE_FP16_KERNELS}
    PLAIN_VARIANTS ${VKFACE_PLAIN_KERNELS}
    INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
    DEPENDS ${kernel_headers})
target_include_directories(vkface_kernels PUBLIC ${PROJECT_SOURCE_DIR})
