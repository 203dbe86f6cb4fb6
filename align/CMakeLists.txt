# Label transfer by audio alignment (the paper's Section 4): audio in, STFT magnitudes, cosine distance, DTW,
# blendshape labels carried along the path. CPU only: no Vulkan, no engine.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(ESPEAK_NG REQUIRED IMPORTED_TARGET espeak-ng)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

# The single-threaded OpenBLAS build, named explicitly: the distance matrix is one GEMM, and the alignment
# is meant to use one core however the system's BLAS alternative is set.
find_path(OPENBLAS_SERIAL_INCLUDE_DIR cblas.h
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial NO_DEFAULT_PATH REQUIRED)
find_library(OPENBLAS_SERIAL_LIBRARY openblas
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial NO_DEFAULT_PATH REQUIRED)

add_library(vkface_align STATIC
    audio.cpp
    spectrogram.cpp
    dtw.cpp
    time_map.cpp
    aligner.cpp
    labels.cpp
    plot.cpp
    label_transfer.cpp
    speech_corpus.cpp)
target_include_directories(vkface_align PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vkface_align SYSTEM PRIVATE ${OPENBLAS_SERIAL_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vkface_align
    PUBLIC vkface_core vkface_rig
    PRIVATE vkface_core_image PkgConfig::SNDFILE PkgConfig::SAMPLERATE PkgConfig::FFTW3F PkgConfig::ESPEAK_NG
            ${OPENBLAS_SERIAL_LIBRARY} opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt)
vkface_warnings(vkface_align)
