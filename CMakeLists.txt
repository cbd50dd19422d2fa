cmake_minimum_required(VERSION 3.25)
project(lbl VERSION 0.1.0 DESCRIPTION "Lattice-Boltzmann light transport in participating media" LANGUAGES CXX)

option(LBL_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(LBL_BUILD_EXAMPLES "Build the example tools" ${PROJECT_IS_TOP_LEVEL})
option(LBL_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

include(cmake/lblDependencies.cmake)

# The library: headers only.
add_library(lbl INTERFACE)
add_library(lbl::lbl ALIAS lbl)
target_compile_features(lbl INTERFACE cxx_std_20)
target_include_directories(lbl INTERFACE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(lbl INTERFACE Eigen3::Eigen xsimd OpenMP::OpenMP_CXX)

# Flags for our own targets (examples, tests, benchmarks): warnings; no
# implicit contraction of a*b+c into FMA, so that the scalar and SIMD
# instantiations of a kernel round alike (the kernels call fma explicitly where
# it pays); and the instruction set the SIMD kernels are compiled for. The default, AVX2 + FMA,
# runs on any x86-64 CPU from 2013 on; "native" tunes for the build machine
# (AVX-512 where it has it; the binary then needs such a CPU); "generic" is
# baseline x86-64 (SSE2). Users of the installed headers choose their own flags.
set(LBL_SIMD_ARCH "avx2" CACHE STRING "Instruction set of lbl's own binaries: avx2, native or generic")
set_property(CACHE LBL_SIMD_ARCH PROPERTY STRINGS avx2 native generic)
add_library(lbl_project_options INTERFACE)
target_compile_options(lbl_project_options INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off)
if(LBL_SIMD_ARCH STREQUAL "avx2")
    target_compile_options(lbl_project_options INTERFACE -mavx2 -mfma)
elseif(LBL_SIMD_ARCH STREQUAL "native")
    target_compile_options(lbl_project_options INTERFACE -march=native)
elseif(NOT LBL_SIMD_ARCH STREQUAL "generic")
    message(FATAL_ERROR "LBL_SIMD_ARCH = ${LBL_SIMD_ARCH}: expected avx2, native or generic")
endif()

# The GL runtime (OSMesa), optional: lbl::gl for the targets that run shaders.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
    pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
endif()
if(TARGET PkgConfig::OSMESA)
    add_library(lbl_gl INTERFACE)
    add_library(lbl::gl ALIAS lbl_gl)
    target_link_libraries(lbl_gl INTERFACE lbl PkgConfig::OSMESA)
    pkg_check_modules(EGL IMPORTED_TARGET egl)
    if(TARGET PkgConfig::EGL)
        target_link_libraries(lbl_gl INTERFACE PkgConfig::EGL)
        target_compile_definitions(lbl_gl INTERFACE LBL_GL_WITH_EGL=1)
    endif()
    # The GLSL scaffolding of shaders/, embedded as string constants.
    set(LBL_SHADER_HEADER ${PROJECT_BINARY_DIR}/generated/lbl/backend/gl/shader_templates.hpp)
    set(shader_text "#pragma once\n// Generated from shaders/ by CMake.\n#include <string_view>\n\nnamespace lbl::glsl::templates {\n")
    foreach(shader stream_collide.comp seed_texture.frag fullscreen.vert)
        file(READ ${PROJECT_SOURCE_DIR}/shaders/${shader} body)
        string(REGEX REPLACE "\\..*$" "" id ${shader})
        string(APPEND shader_text "inline constexpr std::string_view ${id} = R\"lbl(${body})lbl\";\n")
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/${shader})
    endforeach()
    string(APPEND shader_text "}  // namespace lbl::glsl::templates\n")
    file(CONFIGURE OUTPUT ${LBL_SHADER_HEADER} CONTENT "${shader_text}" @ONLY)
    target_include_directories(lbl_gl INTERFACE ${PROJECT_BINARY_DIR}/generated)
else()
    message(STATUS "OSMesa not found: the GL backend and its tests are not built")
endif()

# OpenVDB, optional: lbl::openvdb for the targets that read or write .vdb
# files (include/lbl/io/openvdb.hpp). OpenVDB installs its find module beside
# its libraries, not where CMake looks, and that module fails the whole
# configuration when TBB or Boost.Iostreams is missing, so those are looked
# for quietly first. A function keeps the module's variables out of ours.
function(lbl_find_openvdb)
    find_path(LBL_OPENVDB_MODULE_DIR FindOpenVDB.cmake
        PATHS ${CMAKE_PREFIX_PATH} ${CMAKE_SYSTEM_PREFIX_PATH}
        PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB
        DOC "Folder of OpenVDB's FindOpenVDB.cmake")
    if(NOT LBL_OPENVDB_MODULE_DIR)
        return()
    endif()
    list(APPEND CMAKE_MODULE_PATH ${LBL_OPENVDB_MODULE_DIR})
    find_package(TBB QUIET COMPONENTS tbb)
    find_package(Boost QUIET COMPONENTS iostreams)
    if(NOT TBB_FOUND OR NOT Boost_FOUND)
        return()
    endif()
    find_package(OpenVDB QUIET)
    if(NOT TARGET OpenVDB::openvdb)
        return()
    endif()
    add_library(lbl_openvdb INTERFACE)
    add_library(lbl::openvdb ALIAS lbl_openvdb)
    target_link_libraries(lbl_openvdb INTERFACE lbl OpenVDB::openvdb)
    # Our warning flags are for our code: OpenVDB's headers are system headers.
    target_include_directories(lbl_openvdb SYSTEM INTERFACE ${OpenVDB_INCLUDE_DIRS})
endfunction()
lbl_find_openvdb()
if(NOT TARGET lbl::openvdb)
    message(STATUS "OpenVDB (with TBB and Boost.Iostreams) not found: lbl::openvdb and the .vdb tests are not built")
endif()

install(TARGETS lbl EXPORT lblTargets)
install(DIRECTORY include/lbl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(LBL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/lbl)
install(EXPORT lblTargets NAMESPACE lbl:: DESTINATION ${LBL_CMAKE_DIR})
configure_package_config_file(cmake/lblConfig.cmake.in ${PROJECT_BINARY_DIR}/lblConfig.cmake
    INSTALL_DESTINATION ${LBL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lblConfigVersion.cmake COMPATIBILITY SameMinorVersion
    ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/lblConfig.cmake ${PROJECT_BINARY_DIR}/lblConfigVersion.cmake
    cmake/lblDependencies.cmake
    DESTINATION ${LBL_CMAKE_DIR})

# The scene kernels our tools and tests light scenes with, each compiled once.
include(cmake/lblKernels.cmake)
if(LBL_BUILD_EXAMPLES OR LBL_BUILD_TESTS OR LBL_BUILD_BENCHMARKS)
    lbl_add_kernels(lbl_kernels_cpu BACKENDS cpu LINK lbl_project_options)
    if(TARGET lbl::gl)
        lbl_add_kernels(lbl_kernels_gl BACKENDS gl LINK lbl_project_options)
    endif()
endif()

if(LBL_BUILD_EXAMPLES)
    add_subdirectory(examples)
endif()
if(LBL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(LBL_BUILD_BENCHMARKS)
    add_subdirectory(benchmarks)
endif()
