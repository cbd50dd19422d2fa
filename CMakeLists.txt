cmake_minimum_required(VERSION 3.25)
project(lbl VERSION 0.1.0 DESCRIPTION "Lattice-Boltzmann light transport in participating media" LANGUAGES CXX)

option(LBL_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(LBL_BUILD_EXAMPLES "Build the example tools" ${PROJECT_IS_TOP_LEVEL})
option(LBL_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(LBL_UNITY_BUILD "Compile each tool's parts as one file (faster from scratch; off: a change to one part rebuilds it alone)" ON)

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
# it pays); and the instruction set. The default, "dispatch", builds every
# CPU kernel's stepper for the instruction sets of LBL_ISAS and picks the widest
# the CPU runs (LBL_ISA=sse2|avx2|avx512 picks another), the rest for baseline
# x86-64; "avx2" builds everything for AVX2 + FMA (any x86-64 CPU from 2013
# on); "native" for the build machine (the binary then needs such a CPU);
# "generic" baseline x86-64 (SSE2) alone. Users of the installed headers choose
# their own flags.
set(LBL_SIMD_ARCH "dispatch" CACHE STRING "Instruction set of lbl's own binaries: dispatch, avx2, native or generic")
set_property(CACHE LBL_SIMD_ARCH PROPERTY STRINGS dispatch avx2 native generic)
add_library(lbl_project_options INTERFACE)
target_compile_options(lbl_project_options INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off)
set(LBL_KERNEL_DISPATCH OFF)
if(LBL_SIMD_ARCH STREQUAL "dispatch")
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
        set(LBL_KERNEL_DISPATCH ON)
    else()
        message(STATUS "LBL_SIMD_ARCH=dispatch is for x86-64; ${CMAKE_SYSTEM_PROCESSOR} builds for its own default")
    endif()
elseif(LBL_SIMD_ARCH STREQUAL "avx2")
    target_compile_options(lbl_project_options INTERFACE -mavx2 -mfma)
elseif(LBL_SIMD_ARCH STREQUAL "native")
    target_compile_options(lbl_project_options INTERFACE -march=native)
elseif(NOT LBL_SIMD_ARCH STREQUAL "generic")
    message(FATAL_ERROR "LBL_SIMD_ARCH = ${LBL_SIMD_ARCH}: expected dispatch, avx2, native or generic")
endif()

# Installed: the headers, the CMake package (lblConfig.cmake and every
# cmake/lbl*.cmake it includes; lblTools.cmake is for this build only) and
# the targets, lbl::gl and lbl::openvdb in files of their own that
# lblConfig.cmake loads only where their dependencies are found. All of it
# is the "development" component; the tools are "tools".
set(LBL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/lbl)
install(TARGETS lbl EXPORT lblTargets COMPONENT development)
install(DIRECTORY include/lbl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
install(EXPORT lblTargets NAMESPACE lbl:: DESTINATION ${LBL_CMAKE_DIR} COMPONENT development)

# The GL runtime (OSMesa), optional: lbl::gl for the targets that run shaders.
_lbl_find_gl_dependencies(LBL_HAVE_OSMESA LBL_GL_WITH_EGL LBL_GL_MISSING)
if(LBL_HAVE_OSMESA)
    add_library(lbl_gl INTERFACE)
    add_library(lbl::gl ALIAS lbl_gl)
    set_target_properties(lbl_gl PROPERTIES EXPORT_NAME gl)
    target_link_libraries(lbl_gl INTERFACE lbl PkgConfig::LBL_OSMESA)
    if(LBL_GL_WITH_EGL)
        target_link_libraries(lbl_gl INTERFACE PkgConfig::LBL_EGL)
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
    # Installed beside the headers that include it, where lbl::lbl's include folder finds it.
    target_include_directories(lbl_gl INTERFACE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
    install(FILES ${LBL_SHADER_HEADER} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lbl/backend/gl COMPONENT development)
    install(TARGETS lbl_gl EXPORT lblTargets_gl COMPONENT development)
    install(EXPORT lblTargets_gl NAMESPACE lbl:: DESTINATION ${LBL_CMAKE_DIR} COMPONENT development)
else()
    message(STATUS "OSMesa not found (${LBL_GL_MISSING}): the GL backend and its tests are not built")
endif()

# OpenVDB, optional: lbl::openvdb for the targets that read or write .vdb
# files (include/lbl/io/openvdb.hpp). OpenVDB::openvdb is an imported target,
# so its headers are system headers, out of reach of our warning flags.
_lbl_find_openvdb_dependencies(LBL_HAVE_OPENVDB LBL_OPENVDB_MISSING)
if(LBL_HAVE_OPENVDB)
    add_library(lbl_openvdb INTERFACE)
    add_library(lbl::openvdb ALIAS lbl_openvdb)
    set_target_properties(lbl_openvdb PROPERTIES EXPORT_NAME openvdb)
    target_link_libraries(lbl_openvdb INTERFACE lbl OpenVDB::openvdb)
    # TBB's concurrent_hash_map, inside OpenVDB's trees, casts its sentinel address 0x3 to a node
    # pointer: UBSan's alignment check would stop every sanitized program that holds a grid.
    if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
        target_compile_options(lbl_openvdb INTERFACE $<BUILD_INTERFACE:-fno-sanitize=alignment>)
    endif()
    install(TARGETS lbl_openvdb EXPORT lblTargets_openvdb COMPONENT development)
    install(EXPORT lblTargets_openvdb NAMESPACE lbl:: DESTINATION ${LBL_CMAKE_DIR} COMPONENT development)
else()
    message(STATUS "OpenVDB not found (${LBL_OPENVDB_MISSING}): lbl::openvdb and the .vdb tests are not built")
endif()

# MPI, optional: lbl::mpi for the targets that step a lattice over ranks (include/lbl/mpi/).
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
    add_library(lbl_mpi INTERFACE)
    add_library(lbl::mpi ALIAS lbl_mpi)
    set_target_properties(lbl_mpi PROPERTIES EXPORT_NAME mpi)
    target_link_libraries(lbl_mpi INTERFACE lbl MPI::MPI_CXX)
    install(TARGETS lbl_mpi EXPORT lblTargets_mpi COMPONENT development)
    install(EXPORT lblTargets_mpi NAMESPACE lbl:: DESTINATION ${LBL_CMAKE_DIR} COMPONENT development)
else()
    message(STATUS "MPI not found: lbl::mpi and its tests are not built")
endif()

# lblConfig.cmake needs LBL_GL_WITH_EGL: an installed lbl::gl links EGL if this build did.
configure_package_config_file(cmake/lblConfig.cmake.in ${PROJECT_BINARY_DIR}/lblConfig.cmake
    INSTALL_DESTINATION ${LBL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lblConfigVersion.cmake COMPATIBILITY SameMinorVersion
    ARCH_INDEPENDENT)
file(GLOB LBL_CMAKE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cmake/lbl*.cmake)
list(REMOVE_ITEM LBL_CMAKE_FILES ${PROJECT_SOURCE_DIR}/cmake/lblTools.cmake)
install(FILES ${PROJECT_BINARY_DIR}/lblConfig.cmake ${PROJECT_BINARY_DIR}/lblConfigVersion.cmake ${LBL_CMAKE_FILES}
    ${PROJECT_SOURCE_DIR}/cmake/lblHostIsa.cpp
    DESTINATION ${LBL_CMAKE_DIR} COMPONENT development)

# The tools' helper, lbl_add_tool, and the one CLI11 they share.
if(LBL_BUILD_EXAMPLES OR LBL_BUILD_BENCHMARKS)
    include(cmake/lblTools.cmake)
endif()

# lbl_add_kernels; the scene kernels our tools and tests light scenes with, the slab's steady
# states and Eigen's eigensolvers are built in kernels/.
include(cmake/lblKernels.cmake)

# The instruction sets a dispatching build compiles the CPU kernels for: by default this
# machine's widest and the SSE2 baseline (a third of the kernels' build on an AVX-512 machine
# against all three); "all" for binaries that run any x86-64 CPU at its best (packages, the
# tests that run lbl-cloud as older CPUs); or a list, e.g. avx2,sse2.
set(LBL_ISAS "host" CACHE STRING "Instruction sets of the CPU kernels: host (this machine's widest and sse2), all, or a list such as avx2,sse2")
if(LBL_KERNEL_DISPATCH)
    lbl_kernel_isas(LBL_KERNEL_ISAS "${LBL_ISAS}")
    string(REPLACE ";" ", " isas "${LBL_KERNEL_ISAS}")
    message(STATUS "CPU kernels for ${isas} (LBL_ISAS=${LBL_ISAS})")
endif()

# The scene kernels first, the eigensolvers after the examples: see kernels/CMakeLists.txt.
set(LBL_EIGENVALUES_LATER ON)
if(LBL_BUILD_EXAMPLES OR LBL_BUILD_TESTS OR LBL_BUILD_BENCHMARKS)
    add_subdirectory(kernels)
    add_subdirectory(kernels/slab)
endif()
if(LBL_BUILD_EXAMPLES)
    add_subdirectory(examples)
endif()
# After the examples (a build of lbl-cloud starts its file last), before the tests and
# benchmarks (a whole build's links do not wait for it at the end).
if(LBL_BUILD_EXAMPLES OR LBL_BUILD_TESTS OR LBL_BUILD_BENCHMARKS)
    add_subdirectory(kernels/eigenvalues)
endif()
if(LBL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(LBL_BUILD_BENCHMARKS)
    add_subdirectory(benchmarks)
endif()

