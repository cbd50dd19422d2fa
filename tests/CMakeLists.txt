find_package(Catch2 2 REQUIRED)
include(Catch)

add_executable(lbl-tests
    main.cpp
    test_descriptor.cpp
    test_third_descriptor.cpp
    test_collision.cpp
    test_validation.cpp
    test_diffusion.cpp
    test_lattice.cpp
    test_simd.cpp
    test_in_place.cpp
    test_io.cpp
    test_cloud.cpp
    test_scene.cpp
    test_stability.cpp
    test_extreme.cpp
    test_resample.cpp
    test_render.cpp
    test_pruning.cpp
    test_finite_difference.cpp
    test_monte_carlo.cpp
    test_physical.cpp
    test_scene_physical.cpp
    test_slab_ordinates.cpp
    test_kernel_table.cpp
    test_real_clouds.cpp)
target_link_libraries(lbl-tests PRIVATE lbl::lbl lbl_project_options Catch2::Catch2 lbl_kernels)
# Real volume files for the I/O tests, beside the checkout.
set(LBL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the sample volume files")
target_compile_definitions(lbl-tests PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
# Catch2 and the library's headers are parsed once for all test files (main.cpp defines
# Catch's main, so it compiles on its own).
set_source_files_properties(main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_precompile_headers(lbl-tests PRIVATE <catch2/catch.hpp> <lbl/lattice.hpp>)
catch_discover_tests(lbl-tests)

# A part the build did not find leaves its tests out; where the test preset requires every part
# (LBL_TESTS_REQUIRE=all, CMakePresets.json) that is a failing test, not fewer tests.
foreach(part IN ITEMS openvdb gl)
    if(NOT TARGET lbl::${part})
        add_test(NAME required.${part} COMMAND ${CMAKE_COMMAND} -DPART=lbl::${part}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/require_part.cmake)
    endif()
endforeach()

# The OpenVDB reader and writer, where OpenVDB is installed.
if(TARGET lbl::openvdb)
    add_executable(lbl-vdb-tests main.cpp test_openvdb.cpp)
    target_link_libraries(lbl-vdb-tests PRIVATE lbl::openvdb lbl_project_options Catch2::Catch2 lbl_eigenvalues)
    target_compile_definitions(lbl-vdb-tests PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
    catch_discover_tests(lbl-vdb-tests TEST_PREFIX "vdb: ")
endif()

# The command-line tool: its one-line output, and exit status 2 on bad input.
set(LBL_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.cmake)
function(lbl_cli_test name status regex)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
        "-DCOMMAND=$<TARGET_FILE:lbl-diffusion>;${ARGN}" -P ${LBL_EXPECT})
endfunction()
lbl_cli_test(cli.d1q2 0 "^D_measured=[0-9.e+-]+ D_formula=1\\.5 D_numeric=1\\.5\n" --model d1q2 --rho 0.75 --size 1024 --steps 400)
lbl_cli_test(cli.d3q19 0 "^D_measured=0\\.22[0-9]+ D_formula=0\\.22727272[0-9]* D_numeric=0\\.22727272[0-9]*\n"
    --model d3q19 --sigma-s 0.9 --sigma-a 0.1 --size 24 --steps 20)
lbl_cli_test(cli.bad_rho 2 "rho = 1\\.5 is outside the valid range \\(0, 1\\)" --model d1q2 --rho 1.5)
lbl_cli_test(cli.bad_sigma_t 2 "sigma_t = sigma_s \\+ sigma_a = 2\\.2 is outside the valid range \\(0, 2\\)"
    --model d3q19 --sigma-s 1.7 --sigma-a 0.5)
lbl_cli_test(cli.negative_sigma 2 "sigma_a = -0\\.1 is outside the valid range \\[0, 1\\)" --model d3q19 --sigma-a=-0.1)
lbl_cli_test(cli.nan_g 2 "g = nan is not a number" --model d3q19 --g nan)
lbl_cli_test(cli.bad_size 2 "--size = 0 must be positive" --model d3q19 --size 0)
lbl_cli_test(cli.wrong_flag 2 "--rho applies to --model d1q2 only" --model d3q19 --rho 0.5)
lbl_cli_test(cli.unknown_model 2 "--model: d3q27 not in" --model d3q27)
lbl_cli_test(cli.too_many_threads 2 "--threads = 1e\\+05 is outside the valid range \\[0, 4096\\]" --model d3q19 --threads 100000)
# lbl-stability: the verdict line, the warning for oscillating settings, refused input.
function(lbl_stability_test name status regex)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
        "-DCOMMAND=$<TARGET_FILE:lbl-stability>;${ARGN}" -P ${LBL_EXPECT})
endfunction()
lbl_stability_test(cli.stability_stable 0 "^verdict=stable spectral_radius=[0-9.e+-]+ .*\nreason: every mode decays"
    --model d3q19 --sigma-s 0.9 --sigma-a 0.1 --samples 6)
lbl_stability_test(cli.stability_oscillating 0 "verdict=oscillating .*oscillation=0\\.999[0-9]*.*warning: .*factor 0\\.999"
    --model d3q19 --sigma-s 1.999 --sigma-a 0 --samples 4)
lbl_stability_test(cli.stability_d1q2 0 "^verdict=oscillating .*oscillation=0\\.999998" --model d1q2 --rho 1e-6)
lbl_stability_test(cli.stability_bad_density 2 "--density = 1\\.5 is outside the valid range \\[0, 1\\]"
    --model d1q2 --density 1.5)
lbl_stability_test(cli.stability_bad_g 2 "g = 1 is outside the valid range" --model d3q19 --g 1)
# lbl-slab: the one-line result, JSON, and refused input.
function(lbl_slab_test name status regex)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
        "-DCOMMAND=$<TARGET_FILE:lbl-slab>;${ARGN}" -P ${LBL_EXPECT})
endfunction()
lbl_slab_test(cli.slab_direct 0 "^R=0 T=0\\.36787944[0-9]* T_direct=0\\.36787944[0-9]*\n" --tau 1 --albedo 0)
lbl_slab_test(cli.slab_json 0 "^{\"R\": [0-9.e-]+, \"T\": [0-9.e-]+, \"T_direct\": 0\\.367879[0-9]*, \"steps\": [0-9]+, \"seconds\": [0-9.e-]+, \"cells\": 32, \"extrapolated\": true, \"error\": [0-9.e-]+}"
    --tau 1 --albedo 0.9 --g 0.5 --json)
lbl_slab_test(cli.slab_res_json 0 "\"cells\": 24, \"extrapolated\": false, \"error\": null}" --tau 1 --albedo 0.9 --res 24 --json)
lbl_slab_test(cli.slab_d3q19 0 "^R=[0-9.e-]+ T=[0-9.e-]+ T_direct=0\\.367879[0-9]*\n" --tau 1 --lattice d3q19)
lbl_slab_test(cli.slab_bad_lattice 2 "--lattice: d3q15 not in" --lattice d3q15)
lbl_slab_test(cli.slab_seed 0 "^R=[0-9.e-]+ T=[0-9.e-]+ T_direct=[0-9.e-]+\n" --tau 2 --albedo 0.5 --model seed --res 16)
lbl_slab_test(cli.slab_coarse 0 "warning: optical thickness per cell sigma_t h = 2 > 1" --tau 4 --albedo 0.8 --res 2)
lbl_slab_test(cli.slab_bad_tau 2 "--tau = -1 is outside the valid range \\(0, inf\\)" --tau=-1)
lbl_slab_test(cli.slab_bad_g 2 "--g = 1 is outside the valid range \\(-1, 1\\)" --g 1)
lbl_slab_test(cli.slab_nan_albedo 2 "--albedo = nan is not a number" --albedo nan)
if(TARGET lbl::gl)
    lbl_cli_test(cli.gl_d3q19 0 "^D_measured=0\\.22[0-9]+ D_formula=0\\.22727272[0-9]* D_numeric=0\\.22727272[0-9]*\n"
        --backend gl --model d3q19 --sigma-s 0.9 --sigma-a 0.1 --size 24 --steps 20)
    lbl_cli_test(cli.gl_double 2 "--backend gl computes in float" --backend gl --precision double)
    lbl_cli_test(cli.gl_dump_shaders 0 "wrote .*stream_collide\\.comp"
        --backend gl --size 8 --steps 4 --dump-shaders ${CMAKE_CURRENT_BINARY_DIR})
endif()

# A project outside this tree finds the installed package and runs: one
# install and one consumer build, with the components this build has, whose
# programs consumer.gl and consumer.openvdb then run.
set(LBL_CONSUMER_DIR ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set(LBL_CONSUMER_GL OFF)
if(TARGET lbl::gl)
    set(LBL_CONSUMER_GL ON)
endif()
set(LBL_CONSUMER_OPENVDB OFF)
if(TARGET lbl::openvdb)
    set(LBL_CONSUMER_OPENVDB ON)
endif()
add_test(NAME consumer.find_package COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    "-DGENERATOR=${CMAKE_GENERATOR}" -DWORK_DIR=${LBL_CONSUMER_DIR} -DWITH_GL=${LBL_CONSUMER_GL} -DWITH_OPENVDB=${LBL_CONSUMER_OPENVDB}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(consumer.find_package PROPERTIES FIXTURES_SETUP lbl_consumer)
if(TARGET lbl::gl)
    add_test(NAME consumer.gl COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=^consumer gl ok: "
        -DCOMMAND=${LBL_CONSUMER_DIR}/build/lbl-consumer-gl -P ${LBL_EXPECT})
    set_tests_properties(consumer.gl PROPERTIES FIXTURES_REQUIRED lbl_consumer)
endif()
if(TARGET lbl::openvdb)
    add_test(NAME consumer.openvdb COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=^consumer openvdb (ok|skipped): "
        "-DCOMMAND=${LBL_CONSUMER_DIR}/build/lbl-consumer-openvdb;${LBL_SHARED_DATA}/smoke.vdb" -P ${LBL_EXPECT})
    set_tests_properties(consumer.openvdb PROPERTIES FIXTURES_REQUIRED lbl_consumer
        SKIP_REGULAR_EXPRESSION "consumer openvdb skipped")
endif()

# The README's example builds and runs.
add_test(NAME examples.quickstart COMMAND lbl-quickstart)
set_tests_properties(examples.quickstart PROPERTIES PASS_REGULAR_EXPRESSION "Green-Kubo")

# GLSL generation, checked with the glslang reference compiler.
find_package(Threads REQUIRED)
find_package(glslang CONFIG REQUIRED)
add_executable(lbl-glsl-tests main.cpp test_glsl.cpp)
target_link_libraries(lbl-glsl-tests PRIVATE lbl::lbl lbl_project_options Catch2::Catch2 lbl_eigenvalues
    glslang::glslang glslang::glslang-default-resource-limits)
catch_discover_tests(lbl-glsl-tests TEST_PREFIX "glsl: ")

# The GL runtime on OSMesa: generated shaders run and match the CPU.
if(TARGET lbl::gl)
    add_executable(lbl-gl-tests main.cpp test_gl.cpp test_gl_pruning.cpp test_gl_physical.cpp test_gl_index.cpp)
    target_link_libraries(lbl-gl-tests PRIVATE lbl::gl lbl_project_options Catch2::Catch2
        glslang::glslang glslang::glslang-default-resource-limits lbl_kernels)
    catch_discover_tests(lbl-gl-tests TEST_PREFIX "gl: ")
endif()

# lbl-cloud end to end, and its refusals of bad input.
if(TARGET lbl::openvdb AND TARGET lbl-cloud)
    add_executable(lbl-cloud-tool-tests main.cpp test_cloud_tool.cpp)
    target_link_libraries(lbl-cloud-tool-tests PRIVATE lbl::openvdb lbl_project_options Catch2::Catch2 lbl_eigenvalues)
    target_compile_definitions(lbl-cloud-tool-tests PRIVATE LBL_CLOUD_TOOL="$<TARGET_FILE:lbl-cloud>"
        LBL_SHARED_DATA="${LBL_SHARED_DATA}")
    add_dependencies(lbl-cloud-tool-tests lbl-cloud)
    catch_discover_tests(lbl-cloud-tool-tests)
endif()

# Fuzz harnesses of the file readers: their seed and regression inputs replayed in every build.
add_subdirectory(fuzz)
