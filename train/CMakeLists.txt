# Training the face networks on the engine: batches from a dataset (synth/dataset.hpp) with augmentation on
# the device, the losses, AdaGrad on its schedule, the training loop with its checkpoints, and the
# evaluation of a model on held-out frames. It reads datasets through synth/'s reader, the one reader of that
# format (a deliberate arrow train/ -> synth/ beside ARCHITECTURE.md's face and engine).
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
file(GLOB train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT train_sources OR NOT TARGET vkface_synth)
    return()
endif()
add_library(vkface_train STATIC ${train_sources})
target_include_directories(vkface_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vkface_train
    PUBLIC vkface_core vkface_engine vkface_face vkface_synth nlohmann_json::nlohmann_json
    PRIVATE vkface_core_image opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt)
vkface_warnings(vkface_train)
