# Result<T> and invariant checks, the error handling every module shares, and replacing a file whole
# (files.hpp). No dependencies.
add_library(vkface_core STATIC check.cpp files.cpp)
target_include_directories(vkface_core PUBLIC ${PROJECT_SOURCE_DIR})
vkface_warnings(vkface_core)
