# The synthetic HMD user: performances (speech from espeak-ng, expressions, blinks, head motion), subjects,
# the headset's cameras rendering them, and the datasets and sessions made from them.
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
file(GLOB synth_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT synth_sources)
    return()
endif()
add_library(vkface_synth STATIC ${synth_sources})
target_include_directories(vkface_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_synth
    PUBLIC vkface_core vkface_rig vkface_align vkface_renderer vkface_capture glm::glm nlohmann_json::nlohmann_json
    PRIVATE opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt)
vkface_warnings(vkface_synth)
