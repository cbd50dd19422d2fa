# lbl_add_tool(<name> SOURCES <file>... [GL] [OPENVDB] [KERNELS] [INSTALL] [NO_CLI11] [LIBS <target>...])
# One of our executables: lbl::lbl with our flags and CLI11 (unless NO_CLI11),
# plus LIBS; GL and OPENVDB add lbl::gl / lbl::openvdb and LBL_WITH_GL=1 /
# LBL_WITH_OPENVDB=1 where those targets exist, so a tool builds either way.
# KERNELS links the scene kernels (lbl_kernels_cpu, and lbl_kernels_gl with GL).
# INSTALL installs it as part of the "tools" component. This build's own file:
# not installed.
find_package(CLI11 REQUIRED)

function(lbl_add_tool name)
    cmake_parse_arguments(PARSE_ARGV 1 arg "GL;OPENVDB;KERNELS;INSTALL;NO_CLI11" "" "SOURCES;LIBS")
    if(arg_UNPARSED_ARGUMENTS OR NOT arg_SOURCES)
        message(FATAL_ERROR "lbl_add_tool(${name}): expected SOURCES <file>... [GL] [OPENVDB] [INSTALL] [NO_CLI11] "
            "[LIBS <target>...], got ${ARGN}")
    endif()
    add_executable(${name} ${arg_SOURCES})
    target_link_libraries(${name} PRIVATE lbl::lbl lbl_project_options lbl_eigenvalues)
    if(NOT arg_NO_CLI11)
        target_link_libraries(${name} PRIVATE CLI11::CLI11)
    endif()
    target_link_libraries(${name} PRIVATE ${arg_LIBS})
    if(arg_KERNELS)
        target_link_libraries(${name} PRIVATE lbl_kernels_cpu)
    endif()
    if(arg_GL AND TARGET lbl::gl)
        target_link_libraries(${name} PRIVATE lbl::gl)
        if(arg_KERNELS)
            target_link_libraries(${name} PRIVATE lbl_kernels_gl)
        endif()
        target_compile_definitions(${name} PRIVATE LBL_WITH_GL=1)
    endif()
    if(arg_OPENVDB AND TARGET lbl::openvdb)
        target_link_libraries(${name} PRIVATE lbl::openvdb)
        target_compile_definitions(${name} PRIVATE LBL_WITH_OPENVDB=1)
    endif()
    if(arg_INSTALL)
        install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
    endif()
endfunction()
