# The dependencies of lbl::lbl, found the same way in the build tree and by
# an installed lblConfig.cmake.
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
