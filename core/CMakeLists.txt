# Result<T> and invariant checks: the error handling every module shares. No dependencies.
add_library(vkface_core STATIC check.cpp)
target_include_directories(vkface_core PUBLIC ${PROJECT_SOURCE_DIR})
vkface_warnings(vkface_core)
