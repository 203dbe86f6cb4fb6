# vkface as a library for other programs (docs/DEVELOPING.md, "vkface as a library"): libvkface.so and
# libvkface.a hold the public API (api/, headers in include/vkface/) and the modules it uses, built from the
# same objects as the rest of the build (position-independent for that). Installed with the headers of
# include/ only (the internals are not), the vkface program, a CMake package (find_package(vkface CONFIG):
# vkface::vkface, vkface::vkface_static) and a pkg-config file (vkface.pc). The version is the project()'s.
if(VKFACE_SANITIZE OR VKFACE_FUZZ)
    # An instrumented libvkface.so would need its users to bring the sanitizer's runtime; these builds test.
    message(STATUS "libvkface: off in sanitizer and fuzz builds")
    return()
endif()
set(VKFACE_LIBRARY_MODULES vkface_api vkface_face vkface_rig vkface_engine vkface_kernels vkface_core vkface_volk)
foreach(module IN LISTS VKFACE_LIBRARY_MODULES)
    if(NOT TARGET ${module})
        message(STATUS "libvkface: off (${module} is not in this build)")
        return()
    endif()
endforeach()
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
find_package(SPIRV-Tools REQUIRED) # its imported target is engine/'s, here too

set(library_objects)
foreach(module IN LISTS VKFACE_LIBRARY_MODULES)
    set_target_properties(${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    # Not the precompiled headers, which a target's objects list too.
    list(APPEND library_objects "$<FILTER:$<TARGET_OBJECTS:${module}>,EXCLUDE,[.]gch$>")
endforeach()
# What the modules link privately: libvkface.so holds it (SPIRV-Tools is a static library) or links it.
set(library_deps fmt::fmt SPIRV-Tools-static onnx_proto ${CSV_LIBRARY} Threads::Threads ${CMAKE_DL_LIBS})
set(library_includes $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

add_library(vkface_shared SHARED ${library_objects})
target_include_directories(vkface_shared INTERFACE ${library_includes})
target_link_libraries(vkface_shared PUBLIC Vulkan::Headers PRIVATE ${library_deps})
target_link_options(vkface_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_LIST_DIR}/vkface.map
                                          -Wl,--no-undefined -Wl,--exclude-libs,ALL)
set_target_properties(vkface_shared PROPERTIES OUTPUT_NAME vkface EXPORT_NAME vkface LINKER_LANGUAGE CXX
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    LINK_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/vkface.map)

# libvkface.a: the same objects as one relocatable object, in which volk's vk* function pointers and volk's own
# functions are local. Otherwise, in an application that calls Vulkan through the loader, its calls of
# vkCreateInstance and friends would bind to volk's variables. The package config declares its target.
set(static_object ${CMAKE_BINARY_DIR}/package/vkface_static.o)
set(VKFACE_STATIC_LIBRARY ${CMAKE_BINARY_DIR}/package/libvkface.a)
add_custom_command(OUTPUT ${VKFACE_STATIC_LIBRARY}
    COMMAND ${CMAKE_LINKER} -r -o ${static_object} ${library_objects}
    COMMAND ${CMAKE_OBJCOPY} --wildcard --localize-symbol=vk[A-Z]* --localize-symbol=volk* ${static_object}
    COMMAND ${CMAKE_COMMAND} -E rm -f ${VKFACE_STATIC_LIBRARY}
    COMMAND ${CMAKE_AR} qc ${VKFACE_STATIC_LIBRARY} ${static_object}
    COMMAND ${CMAKE_COMMAND} -E rm -f ${static_object}
    DEPENDS ${VKFACE_LIBRARY_MODULES}
    COMMENT "libvkface.a"
    COMMAND_EXPAND_LISTS VERBATIM)
add_custom_target(vkface_static ALL DEPENDS ${VKFACE_STATIC_LIBRARY})
# What libvkface.a's users link, for the package config and the pkg-config file.
set(VKFACE_STATIC_DEPS "Vulkan::Headers;fmt::fmt;SPIRV-Tools-static;onnx_proto;${CSV_LIBRARY};Threads::Threads;dl")

install(TARGETS vkface_shared EXPORT vkfaceTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${VKFACE_STATIC_LIBRARY} DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/vkface DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS vkface RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/vkface)
install(EXPORT vkfaceTargets NAMESPACE vkface:: DESTINATION ${package_dir})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/vkfaceConfig.cmake.in
    ${CMAKE_BINARY_DIR}/package/vkfaceConfig.cmake INSTALL_DESTINATION ${package_dir}
    PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
# 0.x: a new minor version may break the API.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/package/vkfaceConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/package/vkfaceConfig.cmake ${CMAKE_BINARY_DIR}/package/vkfaceConfigVersion.cmake
    DESTINATION ${package_dir})

# The pkg-config file finds the prefix from where it lies, so `cmake --install --prefix` anywhere works.
file(RELATIVE_PATH VKFACE_PC_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
set(VKFACE_PC_PRIVATE_LIBS "-lSPIRV-Tools -lonnx_proto -lcsv -ldl -pthread")
configure_file(${CMAKE_CURRENT_LIST_DIR}/vkface.pc.in ${CMAKE_BINARY_DIR}/package/vkface.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/package/vkface.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
