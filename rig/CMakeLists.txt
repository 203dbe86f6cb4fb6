# The rig: the 57 blendshapes as data, and the label format (the rig's weights per frame, CSV) with its one
# reader and writer. Uses core only, and libcsv.
find_path(CSV_INCLUDE_DIR csv.h REQUIRED)
find_library(CSV_LIBRARY csv REQUIRED)
add_library(vkface_rig STATIC rig.cpp labels.cpp)
target_include_directories(vkface_rig PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vkface_rig SYSTEM PRIVATE ${CSV_INCLUDE_DIR})
target_link_libraries(vkface_rig PUBLIC vkface_core PRIVATE ${CSV_LIBRARY} fmt::fmt)
vkface_warnings(vkface_rig)
