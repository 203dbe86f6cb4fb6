# Result<T> and invariant checks, the error handling every module shares, and replacing a file whole
# (files.hpp). No dependencies.
add_library(vkface_core STATIC check.cpp files.cpp)
target_include_directories(vkface_core PUBLIC ${PROJECT_SOURCE_DIR})
vkface_warnings(vkface_core)

# Writing images through OpenCV whole or not at all (image_file.hpp), for the modules that use OpenCV anyway.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_library(vkface_core_image STATIC image_file.cpp)
target_link_libraries(vkface_core_image PUBLIC vkface_core PRIVATE opencv_core opencv_imgcodecs fmt::fmt)
vkface_warnings(vkface_core_image)

# Writing WAV files through libsndfile whole or not at all (audio_file.hpp), for capture/ and align/.
find_package(PkgConfig REQUIRED)
pkg_check_modules(VKFACE_CORE_SNDFILE REQUIRED IMPORTED_TARGET sndfile)
add_library(vkface_core_audio STATIC audio_file.cpp)
target_link_libraries(vkface_core_audio PUBLIC vkface_core PRIVATE PkgConfig::VKFACE_CORE_SNDFILE fmt::fmt)
vkface_warnings(vkface_core_audio)
