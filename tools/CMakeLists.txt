# The vkface command line. tools/lib/ holds what several commands (and tests) share; every tools/*.cpp is
# part of the executable, and its subcommands register themselves (commands.hpp).
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
# The double-precision interpreter of engine graphs that the tests check against: the bench's check where OpenCV
# is not in the build (the GPU bundle, cmake/Bundle.cmake), so it is a library of its own.
add_library(vkface_graph_reference STATIC ${PROJECT_SOURCE_DIR}/tests/support/graph_reference.cpp
                                          ${PROJECT_SOURCE_DIR}/tests/support/cpu_reference.cpp
                                          ${PROJECT_SOURCE_DIR}/tests/support/reference.cpp)
target_include_directories(vkface_graph_reference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_graph_reference PUBLIC vkface_engine)
vkface_warnings(vkface_graph_reference)
set_target_properties(vkface_graph_reference PROPERTIES DISABLE_PRECOMPILE_HEADERS ON) # three files
file(GLOB tool_lib_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
add_library(vkface_tools STATIC ${tool_lib_sources})
target_include_directories(vkface_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_tools PUBLIC vkface_engine vkface_graph_reference PRIVATE opencv_core opencv_dnn)
target_compile_definitions(vkface_tools PRIVATE VKFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
vkface_warnings(vkface_tools)

file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# Commands of left-out modules (VKFACE_SKIP_MODULES) are listed in VKFACE_SKIP_TOOLS, by file name.
set(VKFACE_SKIP_TOOLS "" CACHE STRING "tools/*.cpp files to leave out of this build (developer setting)")
foreach(skipped IN LISTS VKFACE_SKIP_TOOLS)
    list(REMOVE_ITEM tool_sources ${CMAKE_CURRENT_SOURCE_DIR}/${skipped})
endforeach()
add_executable(vkface ${tool_sources})
# The version lives in one place: the project() line of the root CMakeLists.txt.
target_compile_definitions(vkface PRIVATE VKFACE_VERSION="${PROJECT_VERSION}")
target_link_libraries(vkface PRIVATE vkface_tools vkface_engine CLI11::CLI11 opencv_core opencv_imgproc
                                     opencv_imgcodecs)
# `vkface dataset sheet` draws with OpenCV.
target_include_directories(vkface SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
foreach(lib vkface_rig vkface_face vkface_renderer vkface_capture vkface_align vkface_synth vkface_stream vkface_train
            vkface_live)
    if(TARGET ${lib})
        target_link_libraries(vkface PRIVATE ${lib})
    endif()
endforeach()
vkface_warnings(vkface)
