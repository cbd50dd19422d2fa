# The dependencies of lbl::lbl and of the optional parts, found the same way
# in the build tree and by an installed lblConfig.cmake.
include(CMakeFindDependencyMacro)
macro(_lbl_find_dependency)
    if(CMAKE_FIND_PACKAGE_NAME STREQUAL "lbl")
        find_dependency(${ARGN})    # from lblConfig.cmake: forwards REQUIRED/QUIET
    else()
        find_package(${ARGN} REQUIRED)  # building lbl itself
    endif()
endmacro()
_lbl_find_dependency(Eigen3 3.3 NO_MODULE)
_lbl_find_dependency(xsimd)
_lbl_find_dependency(OpenMP COMPONENTS CXX)
# Debian's xsimd 8 lists "xtl" as a link dependency without looking for it;
# xsimd needs no xtl symbols, so an empty target stands in when xtl is absent.
if(NOT TARGET xtl)
    find_package(xtl QUIET CONFIG)
    if(NOT TARGET xtl)
        add_library(xtl INTERFACE IMPORTED)
    endif()
endif()

# The optional parts' dependencies, looked for quietly. Each function sets
# its result variables to TRUE or FALSE and <reason> to why a part is missing.
# lbl::gl: OSMesa (PkgConfig::LBL_OSMESA), and EGL (PkgConfig::LBL_EGL) where
# it is found.
function(_lbl_find_gl_dependencies have_osmesa have_egl reason)
    set(${have_osmesa} FALSE PARENT_SCOPE)
    set(${have_egl} FALSE PARENT_SCOPE)
    find_package(PkgConfig QUIET)
    if(NOT PkgConfig_FOUND)
        set(${reason} "pkg-config, which finds OSMesa, was not found" PARENT_SCOPE)
        return()
    endif()
    pkg_check_modules(LBL_OSMESA QUIET IMPORTED_TARGET osmesa)
    if(NOT TARGET PkgConfig::LBL_OSMESA)
        set(${reason} "pkg-config found no osmesa" PARENT_SCOPE)
        return()
    endif()
    set(${have_osmesa} TRUE PARENT_SCOPE)
    pkg_check_modules(LBL_EGL QUIET IMPORTED_TARGET egl)
    if(TARGET PkgConfig::LBL_EGL)
        set(${have_egl} TRUE PARENT_SCOPE)
    else()
        set(${reason} "pkg-config found no egl" PARENT_SCOPE)
    endif()
endfunction()

# lbl::openvdb: OpenVDB::openvdb. OpenVDB installs its find module beside its
# libraries, not where CMake looks, and that module fails the whole
# configuration when TBB or Boost.Iostreams is missing, so those are looked
# for quietly first. The function keeps the module's variables out of ours.
function(_lbl_find_openvdb_dependencies have_openvdb reason)
    set(${have_openvdb} FALSE PARENT_SCOPE)
    find_path(LBL_OPENVDB_MODULE_DIR FindOpenVDB.cmake
        PATHS ${CMAKE_PREFIX_PATH} ${CMAKE_SYSTEM_PREFIX_PATH}
        PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB
        DOC "Folder of OpenVDB's FindOpenVDB.cmake")
    if(NOT LBL_OPENVDB_MODULE_DIR)
        set(${reason} "OpenVDB's FindOpenVDB.cmake was not found (set LBL_OPENVDB_MODULE_DIR)" PARENT_SCOPE)
        return()
    endif()
    list(APPEND CMAKE_MODULE_PATH ${LBL_OPENVDB_MODULE_DIR})
    find_package(TBB QUIET COMPONENTS tbb)
    find_package(Boost QUIET COMPONENTS iostreams)
    if(NOT TBB_FOUND OR NOT Boost_FOUND)
        set(${reason} "OpenVDB needs TBB and Boost.Iostreams, and one of them was not found" PARENT_SCOPE)
        return()
    endif()
    find_package(OpenVDB QUIET)
    if(NOT TARGET OpenVDB::openvdb)
        set(${reason} "OpenVDB was not found by its FindOpenVDB.cmake in ${LBL_OPENVDB_MODULE_DIR}" PARENT_SCOPE)
        return()
    endif()
    set(${have_openvdb} TRUE PARENT_SCOPE)
endfunction()
