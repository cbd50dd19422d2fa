# lbl_add_tool(<name> SOURCES <file>... [ONE_SHOT <file>...] [MPI_SOURCES <file>...] [GL] [OPENVDB] [KERNELS]
#              [INSTALL] [NO_CLI11] [LIBS <target>...])
# One of our executables (and a dependency of lbl-tools): lbl::lbl with our flags and CLI11 (unless NO_CLI11),
# plus LIBS; GL and OPENVDB add lbl::gl / lbl::openvdb and LBL_WITH_GL=1 /
# LBL_WITH_OPENVDB=1 where those targets exist, so a tool builds either way.
# KERNELS links the scene kernels (lbl_kernels). MPI_SOURCES are added, with lbl::mpi and
# LBL_WITH_MPI=1, where MPI is found. ONE_SHOT names the sources
# that run once a run (flags, file glue): optimised builds compile them at -O1,
# where -O3 gains no run time and costs a third more compile time.
# INSTALL installs it as part of the "tools" component. This build's own file:
# not installed.
find_package(CLI11 REQUIRED)
# lbl-tools: every tool, for a build of them all (CI builds them where no optional part is found).
add_custom_target(lbl-tools)

function(lbl_add_tool name)
    cmake_parse_arguments(PARSE_ARGV 1 arg "GL;OPENVDB;KERNELS;INSTALL;NO_CLI11" "" "SOURCES;ONE_SHOT;LIBS;MPI_SOURCES")
    if(arg_UNPARSED_ARGUMENTS OR NOT arg_SOURCES)
        message(FATAL_ERROR "lbl_add_tool(${name}): expected SOURCES <file>... [ONE_SHOT <file>...] [GL] [OPENVDB] "
            "[KERNELS] [INSTALL] [NO_CLI11] [LIBS <target>...], got ${ARGN}")
    endif()
    add_executable(${name} ${arg_ONE_SHOT} ${arg_SOURCES})
    add_dependencies(lbl-tools ${name})
    if(arg_ONE_SHOT AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        # After the configuration's -O3, so it wins; debug builds stay at -O0.
        set_source_files_properties(${arg_ONE_SHOT} TARGET_DIRECTORY ${name} PROPERTIES
            COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo>:-O1>")
    endif()
    target_link_libraries(${name} PRIVATE lbl::lbl lbl_project_options lbl_eigenvalues)
    if(NOT arg_NO_CLI11)
        target_link_libraries(${name} PRIVATE CLI11::CLI11)
    endif()
    target_link_libraries(${name} PRIVATE ${arg_LIBS})
    if(arg_KERNELS)
        target_link_libraries(${name} PRIVATE lbl_kernels)
    endif()
    if(arg_GL AND TARGET lbl::gl)
        target_link_libraries(${name} PRIVATE lbl::gl)
        target_compile_definitions(${name} PRIVATE LBL_WITH_GL=1)
    endif()
    # MPI_SOURCES: built where MPI is found, with LBL_WITH_MPI=1 (the tool also runs under mpirun).
    if(arg_MPI_SOURCES AND TARGET lbl::mpi)
        target_sources(${name} PRIVATE ${arg_MPI_SOURCES})
        target_link_libraries(${name} PRIVATE lbl::mpi)
        target_compile_definitions(${name} PRIVATE LBL_WITH_MPI=1)
    endif()
    if(arg_OPENVDB AND TARGET lbl::openvdb)
        target_link_libraries(${name} PRIVATE lbl::openvdb)
        target_compile_definitions(${name} PRIVATE LBL_WITH_OPENVDB=1)
    endif()
    if(arg_INSTALL)
        install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
    endif()
endfunction()
