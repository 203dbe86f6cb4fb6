# The rig: the 57 blendshapes as data. No dependencies; every module may use it.
add_library(vkface_rig STATIC rig.cpp)
target_include_directories(vkface_rig PUBLIC ${PROJECT_SOURCE_DIR})
vkface_warnings(vkface_rig)
