# Fuzz harnesses of lbl's file readers (fuzz_<name>.cpp, each an LLVMFuzzerTestOneInput).
# Every build: lbl-replay-<name>, the harness with replay_main.cpp, and the test fuzz.<name>.replay,
# which runs it over corpus/<name> (the seeds) and regressions/<name> (inputs that once crashed,
# hung or leaked), so each build, the sanitizer build among them, replays every regression.
# LBL_FUZZ=ON (clang only; the "fuzz" preset): lbl-fuzz-<name>, libFuzzer binaries under ASan and
# UBSan, built by the target lbl-fuzzers and run by scripts/fuzz.
option(LBL_FUZZ "Build the libFuzzer binaries lbl-fuzz-<name> (needs clang)" OFF)
if(LBL_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "LBL_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
            "configure with the fuzz preset or CMAKE_CXX_COMPILER=clang++")
    endif()
    add_custom_target(lbl-fuzzers)
endif()
if(NOT TARGET CLI11::CLI11)
    find_package(CLI11 REQUIRED)
endif()

# A harness's input folder added later is seen at the next build (its parent's time stamp changes).
foreach(folder corpus regressions)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${folder})
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder})
    endif()
endforeach()

# lbl_add_fuzz_harness(<name> [SOURCES <file>...] [INCLUDES <folder>...] [LIBS <target>...])
function(lbl_add_fuzz_harness name)
    cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;INCLUDES;LIBS")
    set(sources fuzz_${name}.cpp ${arg_SOURCES})
    add_executable(lbl-replay-${name} replay_main.cpp ${sources})
    target_include_directories(lbl-replay-${name} PRIVATE ${arg_INCLUDES})
    target_link_libraries(lbl-replay-${name} PRIVATE lbl::lbl lbl_project_options ${arg_LIBS})
    # A replay runs a few small files: -O1 (after the configuration's -O3, so it wins) compiles
    # faster and runs them as fast.
    if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        target_compile_options(lbl-replay-${name} PRIVATE "$<$<CONFIG:Release,RelWithDebInfo>:-O1>")
    endif()
    set(inputs)
    foreach(folder corpus regressions)
        if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/${name})
            list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/${name})
        endif()
    endforeach()
    if(NOT inputs)
        message(FATAL_ERROR "fuzz harness ${name}: no corpus/${name} or regressions/${name} folder to replay")
    endif()
    add_test(NAME fuzz.${name}.replay COMMAND lbl-replay-${name} ${inputs})
    if(LBL_FUZZ)
        add_executable(lbl-fuzz-${name} ${sources})
        target_include_directories(lbl-fuzz-${name} PRIVATE ${arg_INCLUDES})
        target_link_libraries(lbl-fuzz-${name} PRIVATE lbl::lbl lbl_project_options ${arg_LIBS})
        # -O1: several times the inputs per second of -O0, with asserts still on (Debug).
        set(sanitize -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
        target_compile_options(lbl-fuzz-${name} PRIVATE ${sanitize} -O1 -g -fno-omit-frame-pointer)
        target_link_options(lbl-fuzz-${name} PRIVATE ${sanitize})
        add_dependencies(lbl-fuzzers lbl-fuzz-${name})
    endif()
endfunction()

# The Mitsuba .vol reader (include/lbl/io/mitsuba_vol.hpp).
lbl_add_fuzz_harness(vol)
# lbl-cloud's scene file, parsed by the tool's own flags (examples/cloud_options.cpp).
lbl_add_fuzz_harness(scene SOURCES ${PROJECT_SOURCE_DIR}/examples/cloud_options.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/examples LIBS CLI11::CLI11 lbl_eigenvalues)
# The OpenVDB reader (include/lbl/io/openvdb.hpp), where OpenVDB is found.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_vdb.cpp AND TARGET lbl::openvdb)
    lbl_add_fuzz_harness(vdb LIBS lbl::openvdb lbl_eigenvalues)
endif()
