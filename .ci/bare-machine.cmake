# A toolchain file that makes a configure step see the machine as a newcomer's: none of lbl's
# optional parts found (MPI, OpenVDB, and pkg-config, which finds OSMesa and EGL), whatever is
# installed. .ci/run configures the README's main command with it (CMAKE_TOOLCHAIN_FILE in the
# environment), so that a tool which needs a part it may lack fails CI, not a newcomer's build.
set(CMAKE_DISABLE_FIND_PACKAGE_MPI ON)
set(CMAKE_DISABLE_FIND_PACKAGE_OpenVDB ON)
set(CMAKE_DISABLE_FIND_PACKAGE_PkgConfig ON)
