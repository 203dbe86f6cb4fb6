// TinyGLTF's implementation (and stb's image reading and writing, which it uses), built into the GPU bundle's
// programs: Debian ships both as shared libraries only, and the bundle must not need them.
#define TINYGLTF_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <tiny_gltf.h>
