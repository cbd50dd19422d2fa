find_package(Catch2 2 REQUIRED)
include(Catch)

# The test programs check results, not speed: -O1 and the per-site code not forced inline
# (core/value.hpp), the same results bit for bit in two thirds of the compile time (the kernels
# they light scenes with are lbl_kernels', built for speed). Catch's main, and with it Catch's
# implementation, compiled once for all of them.
add_library(lbl_test_options INTERFACE)
target_compile_definitions(lbl_test_options INTERFACE LBL_INLINE=inline)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(lbl_test_options INTERFACE "$<$<CONFIG:Release,RelWithDebInfo>:-O1>")
endif()
add_library(lbl_catch_main STATIC main.cpp)
target_link_libraries(lbl_catch_main PUBLIC Catch2::Catch2 lbl_test_options PRIVATE lbl_project_options)

# A Catch program's tests for ctest. In a program with tests tagged [long] (LONG), the long
# numerical studies, those are labelled "long": the sanitize test preset leaves them out
# (docs/reliability.md). Hidden tests ([.name]) stay out of both.
function(lbl_discover_tests target)
    cmake_parse_arguments(PARSE_ARGV 1 arg "LONG" "" "")
    if(NOT arg_LONG)
        catch_discover_tests(${target} ${arg_UNPARSED_ARGUMENTS})
        return()
    endif()
    catch_discover_tests(${target} TEST_SPEC "~[.]~[long]" ${arg_UNPARSED_ARGUMENTS})
    catch_discover_tests(${target} TEST_SPEC "[long]" ${arg_UNPARSED_ARGUMENTS} PROPERTIES LABELS long)
endfunction()

add_executable(lbl-tests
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
    test_real_clouds.cpp
    test_memory.cpp
    test_reflection_blocks.cpp
    test_isa.cpp
    test_half.cpp
    test_sweep.cpp)
target_link_libraries(lbl-tests PRIVATE lbl::lbl lbl_project_options lbl_catch_main lbl_kernels lbl_slab)
# Real volume files for the I/O tests, beside the checkout.
set(LBL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the sample volume files")
target_compile_definitions(lbl-tests PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
# Catch2 and the library's headers are parsed once for all test files.
target_precompile_headers(lbl-tests PRIVATE <catch2/catch.hpp> <lbl/lattice.hpp>)
lbl_discover_tests(lbl-tests LONG)

# The headers include no layer above their own (cmake/lblLayers.cmake), and the check refuses a
# copy of them that does.
set(LBL_LAYER_CHECK ${PROJECT_SOURCE_DIR}/cmake/lblCheckLayers.cmake)
add_test(NAME layers.include_direction COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/include -P ${LBL_LAYER_CHECK})
add_test(NAME layers.check_fails COMMAND ${CMAKE_COMMAND} -DCHECK=${LBL_LAYER_CHECK} -DROOT=${PROJECT_SOURCE_DIR}/include
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/layers_check_fails -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_fails.cmake)

# A part the build did not find leaves its tests out; where the test preset requires every part
# (LBL_TESTS_REQUIRE=all, CMakePresets.json) that is a failing test, not fewer tests.
foreach(part IN ITEMS openvdb gl mpi)
    if(NOT TARGET lbl::${part})
        add_test(NAME required.${part} COMMAND ${CMAKE_COMMAND} -DPART=lbl::${part}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/require_part.cmake)
    endif()
endforeach()

# Lattices stepped over MPI ranks, where MPI is installed: 1 to 4 ranks (3: uneven blocks; 4: two
# axes split, edges crossed) and 8 (three axes, corners), one thread each, oversubscribed.
if(TARGET lbl::mpi)
    add_executable(lbl-mpi-tests mpi/main.cpp mpi/test_cloud.cpp mpi/test_distributed_lattice.cpp mpi/test_lighting.cpp)
    target_link_libraries(lbl-mpi-tests PRIVATE lbl::mpi lbl_project_options lbl_test_options Catch2::Catch2 lbl_kernels
        lbl_eigenvalues)
    foreach(ranks IN ITEMS 1 2 3 4 8)
        add_test(NAME mpi.ranks_${ranks} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks}
            --oversubscribe ${MPIEXEC_PREFLAGS} $<TARGET_FILE:lbl-mpi-tests> ${MPIEXEC_POSTFLAGS})
        # Open MPI refuses root unless told; its shared-memory copy between processes (CMA) is
        # refused in containers without ptrace rights; LeakSanitizer would report Open MPI's own
        # allocations.
        set_tests_properties(mpi.ranks_${ranks} PROPERTIES PROCESSORS 2 ENVIRONMENT
            "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none;ASAN_OPTIONS=detect_leaks=0")
    endforeach()
endif()

# The OpenVDB reader and writer, where OpenVDB is installed.
if(TARGET lbl::openvdb)
    add_executable(lbl-vdb-tests test_openvdb.cpp study_sweeps.cpp)
    target_link_libraries(lbl-vdb-tests PRIVATE lbl::openvdb lbl_project_options lbl_catch_main lbl_kernels lbl_slab)
    target_compile_definitions(lbl-vdb-tests PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
    lbl_discover_tests(lbl-vdb-tests TEST_PREFIX "vdb: ")
endif()

# The command-line tools: their output, exit status 2 on bad input. expect.cmake checks the exit
# status and a regex; expect_values.cmake also checks numbers against known answers, each CHECKS
# item "<regex whose group is the number>|<low>|<high>" (NaN or a missing number fails).
set(LBL_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.cmake)
set(LBL_EXPECT_VALUES ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_values.cmake)
function(lbl_value_test name program status)
    cmake_parse_arguments(PARSE_ARGV 3 T "" "REGEX;REJECT" "CHECKS;ARGS")
    list(LENGTH T_CHECKS count)
    set(defines -DSTATUS=${status} -DCHECKS=${count})
    set(i 0)
    foreach(check IN LISTS T_CHECKS)
        math(EXPR i "${i} + 1")
        list(APPEND defines "-DCHECK_${i}=${check}")
    endforeach()
    if(DEFINED T_REGEX)
        list(APPEND defines "-DREGEX=${T_REGEX}")
    endif()
    if(DEFINED T_REJECT)
        list(APPEND defines "-DREJECT=${T_REJECT}")
    endif()
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} ${defines} "-DCOMMAND=${program};${T_ARGS}" -P ${LBL_EXPECT_VALUES})
endfunction()
function(lbl_cli_test name status regex)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
        "-DCOMMAND=$<TARGET_FILE:lbl-diffusion>;${ARGN}" -P ${LBL_EXPECT})
endfunction()
# lbl-diffusion: D within the 0.5% the unit tests ask of the pulse (test_diffusion.cpp), formula and
# Green-Kubo to the 9 digits printed.
set(LBL_D_NUMBER "([0-9.e+-]+)")
lbl_value_test(cli.d1q2 $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan|warning"
    CHECKS "D_measured=${LBL_D_NUMBER}|1.4925|1.5075" "D_formula=${LBL_D_NUMBER}|1.49999999|1.50000001"
           "D_numeric=${LBL_D_NUMBER}|1.49999999|1.50000001"
    ARGS --model d1q2 --rho 0.75 --size 1024 --steps 400)
# rho 0.95: the flux correlations decay as 0.9^t, 66 steps to 1e-3; from step 200 they are gone.
lbl_value_test(cli.d1q2_settled $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan|warning: D is measured"
    CHECKS "D_measured=${LBL_D_NUMBER}|9.4525|9.5475" "D_numeric=${LBL_D_NUMBER}|9.49999999|9.50000001"
    ARGS --model d1q2 --rho 0.95 --size 4096 --steps 400)
set(LBL_D3Q19_CHECKS "D_measured=${LBL_D_NUMBER}|0.2261363636|0.2284090909"
    "D_formula=${LBL_D_NUMBER}|0.22727271|0.22727274" "D_numeric=${LBL_D_NUMBER}|0.22727271|0.22727274")
lbl_value_test(cli.d3q19 $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan" CHECKS ${LBL_D3Q19_CHECKS}
    ARGS --model d3q19 --sigma-s 0.9 --sigma-a 0.1 --size 24 --steps 20)
# Measured before the oscillating mode (factor 0.99) has decayed: a warning naming the steps needed.
lbl_cli_test(cli.d3q19_unsettled 0 "factor 0\\.99 per step and needs 688 steps to fall to 1e-3.*use --steps 1376 or more"
    --model d3q19 --sigma-s 1.9 --sigma-a 0.09 --size 8 --steps 4)
lbl_cli_test(cli.d1q2_unsettled 0 "D is measured from step 50 .* needs 66 steps .*use --steps 132 or more"
    --model d1q2 --rho 0.95 --size 4096 --steps 100)
# The anisotropic model has no formula: no D_formula, no nan; HG near g = +-1 stays finite (the
# limits: forward scattering changes no direction, backward reverses it).
lbl_value_test(cli.anisotropic $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan|formula"
    REGEX "^D_measured=[0-9.e+-]+ D_numeric=[0-9.e+-]+\n" CHECKS "D_numeric=${LBL_D_NUMBER}|0.63082743|0.63082744"
    ARGS --model d3q19 --g 0.5 --size 8 --steps 20)
lbl_value_test(cli.g_forward $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan|diverged"
    CHECKS "D_numeric=${LBL_D_NUMBER}|4.3181818|4.3181819" ARGS --model d3q19 --g 0.999999999 --size 8 --steps 4)
lbl_value_test(cli.g_backward $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan|diverged"
    CHECKS "D_numeric=${LBL_D_NUMBER}|0.011961722|0.011961723" ARGS --model d3q19 --g -0.99999999999 --size 8 --steps 4)
lbl_cli_test(cli.rho_cancels 2 "rho = 1e-320: the Green-Kubo sum for D cancels to rounding.*rho above about 3e-8"
    --model d1q2 --rho 1e-320)
lbl_cli_test(cli.sigma_t_cancels 2 "sigma_s = 1\\.99999999, sigma_a = 0: the Green-Kubo sum for D cancels"
    --model d3q19 --sigma-s 1.99999999 --sigma-a 0)
lbl_cli_test(cli.bad_rho 2 "rho = 1\\.5 is outside the valid range \\(0, 1\\)" --model d1q2 --rho 1.5)
lbl_cli_test(cli.bad_sigma_t 2 "sigma_t = sigma_s \\+ sigma_a = 2\\.2 is outside the valid range \\(0, 2\\)"
    --model d3q19 --sigma-s 1.7 --sigma-a 0.5)
lbl_cli_test(cli.negative_sigma 2 "sigma_a = -0\\.1 is outside the valid range \\[0, 1\\)" --model d3q19 --sigma-a=-0.1)
lbl_cli_test(cli.nan_g 2 "g = nan is not a number" --model d3q19 --g nan)
lbl_cli_test(cli.bad_size 2 "--size = 0 must be positive" --model d3q19 --size 0)
lbl_cli_test(cli.wrong_flag 2 "--rho applies to --model d1q2 only" --model d3q19 --rho 0.5)
lbl_cli_test(cli.unknown_model 2 "--model: d3q27 not in" --model d3q27)
lbl_cli_test(cli.too_many_threads 2 "--threads = 1e\\+05 is outside the valid range \\[0, 4096\\]" --model d3q19 --threads 100000)
# A lattice larger than the memory allowed (LBL_MEMORY_LIMIT: the same on any machine): refused before it is made.
lbl_cli_test(cli.d3q19_memory 2 "a D3Q19 lattice of 1000 x 1000 x 1000 sites needs [0-9.]+ GB, and [0-9.]+ [kMG]?B of memory is available"
    --model d3q19 --size 1000)
set_tests_properties(cli.d3q19_memory PROPERTIES ENVIRONMENT LBL_MEMORY_LIMIT=1G)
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
# lbl-slab: R and T against docs/validation.md's table (the extrapolated lattice, printed to 4
# digits, within 5e-4: its error estimate is ~1e-4) and exact values where the model has them.
function(lbl_slab_test name status regex)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
        "-DCOMMAND=$<TARGET_FILE:lbl-slab>;${ARGN}" -P ${LBL_EXPECT})
endfunction()
set(LBL_NUMBER "([0-9.e+-]+)")
lbl_slab_test(cli.slab_direct 0 "^R=0 T=0\\.36787944[0-9]* T_direct=0\\.36787944[0-9]*\n" --tau 1 --albedo 0)
# tau 1, albedo 0.9, g 0.5 on D3Q27: 0.1257 / 0.7321 (exact 0.1298 / 0.7391); T_direct = exp(-1).
lbl_value_test(cli.slab_json $<TARGET_FILE:lbl-slab> 0 REJECT "nan|warning"
    REGEX "\"cells\": 32, \"extrapolated\": true, \"error\": [0-9.e-]+}"
    CHECKS "\"R\": ${LBL_NUMBER}|0.1252|0.1262" "\"T\": ${LBL_NUMBER}|0.7316|0.7326"
           "\"T_direct\": ${LBL_NUMBER}|0.36787943|0.36787945" "\"error\": ${LBL_NUMBER}|0|0.001"
    ARGS --tau 1 --albedo 0.9 --g 0.5 --json)
# One lattice of 24 cells: first order in tau / cells, from above, within 0.003 of the extrapolated
# 0.2574 / 0.5887 (64, 128, 256 cells: 0.2580, 0.2577, 0.2575).
lbl_value_test(cli.slab_res_json $<TARGET_FILE:lbl-slab> 0 REJECT "nan|warning"
    REGEX "\"cells\": 24, \"extrapolated\": false, \"error\": null}"
    CHECKS "\"R\": ${LBL_NUMBER}|0.2574|0.2604" "\"T\": ${LBL_NUMBER}|0.5887|0.5917"
    ARGS --tau 1 --albedo 0.9 --res 24 --json)
# D3Q19 at tau 1, albedo 0.9, g 0: 0.2534 / 0.5865.
lbl_value_test(cli.slab_d3q19 $<TARGET_FILE:lbl-slab> 0 REJECT "nan|warning"
    CHECKS "R=${LBL_NUMBER}|0.2529|0.2539" "T=${LBL_NUMBER}|0.5860|0.5870" "T_direct=${LBL_NUMBER}|0.36787943|0.36787945"
    ARGS --tau 1 --lattice d3q19)
# The seed model conserves photons (R + T = 1 at any albedo; scene::SlabProblem): at 16 cells
# R = 16/31, T = 15/31, and its unscattered part is (1 - tau / cells)^cells = 0.875^16.
lbl_value_test(cli.slab_seed $<TARGET_FILE:lbl-slab> 0 REJECT "nan|warning"
    CHECKS "R=${LBL_NUMBER}|0.516129|0.5161291" "T=${LBL_NUMBER}|0.483870|0.4838710"
           "T_direct=${LBL_NUMBER}|0.11806708|0.11806710"
    ARGS --tau 2 --albedo 0.5 --model seed --res 16)
lbl_value_test(cli.slab_coarse $<TARGET_FILE:lbl-slab> 0 REJECT "nan|voxel size"
    REGEX "warning: optical thickness per cell sigma_t h = 2 > 1: .*use --res 4 or more"
    CHECKS "R=${LBL_NUMBER}|0|1" "T=${LBL_NUMBER}|0|1" ARGS --tau 4 --albedo 0.8 --res 2)
lbl_slab_test(cli.slab_bad_lattice 2 "--lattice: d3q15 not in" --lattice d3q15)
lbl_slab_test(cli.slab_bad_tau 2 "--tau = -1 is outside the valid range \\(0, inf\\)" --tau=-1)
lbl_slab_test(cli.slab_bad_g 2 "--g = 1 is outside the valid range \\(-1, 1\\)" --g 1)
lbl_slab_test(cli.slab_nan_albedo 2 "--albedo = nan is not a number" --albedo nan)
# Too large for memory: refused before anything is allocated, naming the memory and the flag.
lbl_slab_test(cli.slab_tau_memory 2 "--tau 1e\\+09: a lattice of 32000000000 cells needs [0-9.]+ [kMGTPE]B, and [0-9.]+ [kMGTPE]?B of memory is available; use a smaller --tau"
    --tau 1e9)
lbl_slab_test(cli.slab_res_memory 2 "--res 100000000000: a lattice of 100000000000 cells needs .* of memory is available; use a smaller --res"
    --res 100000000000)
lbl_slab_test(cli.slab_tau_cells 2 "tau = 1e\\+300 needs more than 2\\^50 cells" --tau 1e300)
lbl_slab_test(cli.slab_bad_progress 2 "--progress: sometimes not in" --progress sometimes)
if(TARGET lbl::gl)
    lbl_value_test(cli.gl_d3q19 $<TARGET_FILE:lbl-diffusion> 0 REJECT "nan" CHECKS ${LBL_D3Q19_CHECKS}
        ARGS --backend gl --model d3q19 --sigma-s 0.9 --sigma-a 0.1 --size 24 --steps 20)
    lbl_cli_test(cli.gl_double 2 "--backend gl computes in float" --backend gl --precision double)
    lbl_cli_test(cli.gl_dump_shaders 0 "wrote .*stream_collide\\.comp"
        --backend gl --size 8 --steps 4 --dump-shaders ${CMAKE_CURRENT_BINARY_DIR})
    # A folder that takes no new file (even root's: /proc): refused before the run, not after it.
    if(EXISTS /proc/self)
        lbl_cli_test(cli.gl_dump_shaders_unwritable 2
            "--dump-shaders /proc/stream_collide.comp: cannot write: a file cannot be made in /proc"
            --backend gl --size 8 --steps 4 --dump-shaders /proc)
    endif()
endif()
# lbl-phase: the table and its error estimate (Green-Kubo against formula (8) at g = 0); a medium whose
# D no double holds is refused before the table, not printed as nan or inf.
lbl_value_test(cli.phase_table $<TARGET_FILE:lbl-phase> 0 REJECT "nan|inf"
    CHECKS "formula \\(8\\): relative error ([0-9.e+-]+)|0|1e-6" ARGS --g 0 0.5 0.9)
add_test(NAME cli.phase_no_finite_d COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=--sigma-s 1e-320 and --sigma-a 0 give no diffusion coefficient double precision resolves"
    "-DCOMMAND=$<TARGET_FILE:lbl-phase>;--g;0.5;--sigma-s;1e-320;--sigma-a;0" -P ${LBL_EXPECT})

# lbl-cloud's scene files (tests/cli/scenes): what is wrong, with its line; all before any run.
if(TARGET lbl-cloud)
    # lbl-cloud with the arguments after the regex: exits with `status`, its output matching `regex`.
    function(lbl_cloud_test name status regex)
        add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DSTATUS=${status} "-DREGEX=${regex}"
            "-DCOMMAND=$<TARGET_FILE:lbl-cloud>;${ARGN}" -P ${LBL_EXPECT})
    endfunction()
    set(scenes ${CMAKE_CURRENT_SOURCE_DIR}/cli/scenes)
    function(lbl_scene_test name regex scene)
        lbl_cloud_test(${name} 2 "${regex}" --scene ${scenes}/${scene} --output ${CMAKE_CURRENT_BINARY_DIR}/scene-test.png)
    endfunction()
    lbl_scene_test(cli.scene_duplicate "the scene file sets sigma-s twice \\(lines 2 and 5\\)" duplicate.toml)
    lbl_scene_test(cli.scene_no_equals "scene file line 3: expected name = value, not 'this line has no equals sign'"
        no_equals.toml)
    lbl_scene_test(cli.scene_no_name "scene file line 2: expected name = value: the name before = is missing" no_name.toml)
    lbl_scene_test(cli.scene_unknown "the scene file sets sigma-x \\(line 2\\), which is no setting" unknown.toml)
    lbl_scene_test(cli.scene_section "the scene file has a section \\[camera\\]" section.toml)
    lbl_scene_test(cli.scene_open_section "scene file line 1: a section header '\\[camera' without its closing \\]"
        open_section.toml)
    lbl_scene_test(cli.scene_open_array "scene file line 1: the value's \\[ is never closed by \\]" open_array.toml)
    lbl_scene_test(cli.scene_empty_value "the scene file sets sigma-s to nothing \\(line 1\\)" empty_value.toml)
    lbl_scene_test(cli.scene_hex_integer "--size: '0x10' is not a decimal integer" hex_size.toml)
    # A name set on adjacent lines (which CLI11 joins into one setting of two values), also where
    # the command line sets it; a byte-order mark before the first name is read past.
    lbl_scene_test(cli.scene_duplicate_adjacent "the scene file sets size twice \\(lines 1 and 2\\)" duplicate_adjacent.toml)
    lbl_cloud_test(cli.scene_duplicate_flag_too 2 "the scene file sets size twice \\(lines 1 and 2\\)"
        --size 8 --scene ${scenes}/duplicate_adjacent.toml --output ${CMAKE_CURRENT_BINARY_DIR}/scene-test.png)
    lbl_cloud_test(cli.scene_byte_order_mark 0 "lattice +12 x 12 x 12 = 1728 sites"
        --scene ${scenes}/byte_order_mark.toml --width 16 --height 12 --output ${CMAKE_CURRENT_BINARY_DIR}/scene-bom.png)
    # Integers are decimal (tool.hpp's decimal_integer): a leading zero is no octal, 08 no error,
    # hexadecimal and numbers past 64 bits are refused (CLI11 alone reads 010 as 8, saturates).
    function(lbl_cloud_flag_test name status regex)
        lbl_cloud_test(${name} ${status} "${regex}" --width 16 --height 12
            --output ${CMAKE_CURRENT_BINARY_DIR}/flag-test.png ${ARGN})
    endfunction()
    lbl_cloud_flag_test(cli.decimal_leading_zero 0 "lattice +10 x 10 x 10 = 1000 sites" --size 010)
    lbl_cloud_flag_test(cli.decimal_zero_eight 0 "lattice +8 x 8 x 8 = 512 sites" --size 08)
    lbl_cloud_flag_test(cli.decimal_hex 2 "--width: '0x20' is not a decimal integer" --size 8 --width 0x20)
    lbl_cloud_flag_test(cli.decimal_overflow 2 "--max-steps: 99999999999999999999 is beyond a 64-bit integer's range"
        --size 8 --max-steps 99999999999999999999)
    lbl_cloud_flag_test(cli.decimal_negative 2 "--size = -8 must be positive" --size -8)
    # What would overflow the lattice's float arithmetic is refused before the run (once: exit 1
    # after the lighting had started).
    lbl_cloud_flag_test(cli.overflow_coefficients 2 "sigma_s \\+ sigma_a = inf per unit length at voxel size .* past the 1e\\+30"
        --size 8 --sigma-s 1e308 --sigma-a 1e308)
    lbl_cloud_flag_test(cli.overflow_thickness 2 "is an optical thickness of [0-9.e+]+ per voxel, past the 1e\\+30"
        --size 8 --sigma-s 1e39 --sigma-a 1e39 --solver step)
    lbl_cloud_flag_test(cli.overflow_sun 2 "sun intensity = 1e\\+308 is outside the valid range \\[0, 1e\\+30\\]"
        --size 8 --sun-intensity 1e308 --solver step)
    # Past the memory (the same limit on any machine): the largest lattice of the proportions that fits,
    # not the lattice asked for (a n overflowed 64 bits); for an image too thin to keep its proportions,
    # the widest of its height (once "not even a one-pixel image fits").
    lbl_cloud_test(cli.memory_huge_lattice 2
        "the largest lattice of its proportions that fits is [1-9][0-9]?[0-9]?[0-9]? x [0-9]+ x [0-9]+\n"
        --size 4000000000000 --output ${CMAKE_CURRENT_BINARY_DIR}/flag-test.png)
    lbl_cloud_test(cli.memory_thin_image 2
        "a 2147483647 x 1 image needs .* the widest image of its height that fits is [0-9]+ x 1\n"
        --size 8 --width 2147483647 --height 1 --output ${CMAKE_CURRENT_BINARY_DIR}/flag-test.png)
    set_tests_properties(cli.memory_huge_lattice cli.memory_thin_image PROPERTIES ENVIRONMENT LBL_MEMORY_LIMIT=8G)
    # No light: the field never changes, which is exact (no "estimated error nan"), by either solver.
    lbl_cloud_flag_test(cli.no_light_step 0 "residual +0 \\(tolerance [0-9.e+-]+, converged\\); estimated error 0\n"
        --size 16 --sun-intensity 0 --sky 0 --solver step)
    lbl_cloud_flag_test(cli.no_light_sweep 0 "residual +0 \\(tolerance [0-9.e+-]+, converged\\); estimated error 0\n"
        --size 16 --sun-intensity 0 --sky 0 --solver sweep)
endif()

# The instruction set chosen at run time, on CPUs this one is not: lbl-cloud under QEMU's user
# mode as a Haswell (AVX2, no AVX-512) and a Nehalem (no AVX), where an instruction of a wider
# set anywhere but in its own stepper would end the run (SIGILL). QEMU cannot run AVX-512, so the
# widest set is checked on a CPU that has it by test_isa.cpp alone. Not in sanitized builds:
# QEMU cannot give AddressSanitizer its shadow memory.
# Each set is checked where the build has it (LBL_ISAS=all: every one); a build without every set
# (LBL_ISAS=host) has a failing required.isas where the test preset requires every part.
if(TARGET lbl-cloud AND LBL_KERNEL_DISPATCH AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    if(NOT LBL_KERNEL_ISAS STREQUAL LBL_ALL_ISAS)
        string(REPLACE ";" ", " isas "${LBL_KERNEL_ISAS}")
        add_test(NAME required.isas COMMAND ${CMAKE_COMMAND} -DPART=LBL_ISAS=all
            "-DWHY=the CPU kernels are built for ${isas} alone (LBL_ISAS=${LBL_ISAS}; configure with -DLBL_ISAS=all)"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/require_part.cmake)
    endif()
    find_program(LBL_QEMU_X86_64 qemu-x86_64)
    if(LBL_QEMU_X86_64)
        foreach(cpu_isa IN ITEMS "Haswell|avx2" "Nehalem|sse2")
            string(REPLACE "|" ";" cpu_isa "${cpu_isa}")
            list(GET cpu_isa 0 cpu)
            list(GET cpu_isa 1 isa)
            if(NOT isa IN_LIST LBL_KERNEL_ISAS)
                continue()
            endif()
            add_test(NAME cli.isa_${isa} COMMAND ${CMAKE_COMMAND} -DSTATUS=0
                "-DREGEX=backend +cpu ${isa} .*files +.*isa-${isa}\\.png"
                "-DCOMMAND=${LBL_QEMU_X86_64};-cpu;${cpu};$<TARGET_FILE:lbl-cloud>;--size;16;--width;32;--height;24;--output;${CMAKE_CURRENT_BINARY_DIR}/isa-${isa}.png"
                -P ${LBL_EXPECT})
        endforeach()
    else()
        add_test(NAME required.qemu COMMAND ${CMAKE_COMMAND} -DPART=qemu-x86_64
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/require_part.cmake)
    endif()
endif()

# Half storage: the physical model on the CPU stores it and says so; elsewhere it is refused.
if(TARGET lbl-cloud)
    add_test(NAME cli.storage_half COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=backend +cpu .*half populations"
        "-DCOMMAND=$<TARGET_FILE:lbl-cloud>;--size;16;--width;32;--height;24;--storage;half;--output;${CMAKE_CURRENT_BINARY_DIR}/storage-half.png"
        -P ${LBL_EXPECT})
    add_test(NAME cli.storage_half_seed COMMAND ${CMAKE_COMMAND} -DSTATUS=2
        "-DREGEX=--storage half: the physical model on the CPU backend stores half \\(this run: the seed's model\\)"
        "-DCOMMAND=$<TARGET_FILE:lbl-cloud>;--size;16;--model;seed;--storage;half;--output;${CMAKE_CURRENT_BINARY_DIR}/storage-seed.png"
        -P ${LBL_EXPECT})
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
# Long: an install and a second project's build (labelled so, the sanitize preset leaves the three out).
# Its cost puts it first in a parallel ctest, which runs the short tests beside it.
set_tests_properties(consumer.find_package PROPERTIES FIXTURES_SETUP lbl_consumer LABELS long COST 100)
if(TARGET lbl::gl)
    add_test(NAME consumer.gl COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=^consumer gl ok: "
        -DCOMMAND=${LBL_CONSUMER_DIR}/build/lbl-consumer-gl -P ${LBL_EXPECT})
    set_tests_properties(consumer.gl PROPERTIES FIXTURES_REQUIRED lbl_consumer LABELS long)
endif()
if(TARGET lbl::openvdb)
    add_test(NAME consumer.openvdb COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=^consumer openvdb (ok|skipped): "
        "-DCOMMAND=${LBL_CONSUMER_DIR}/build/lbl-consumer-openvdb;${LBL_SHARED_DATA}/smoke.vdb" -P ${LBL_EXPECT})
    set_tests_properties(consumer.openvdb PROPERTIES FIXTURES_REQUIRED lbl_consumer LABELS long
        SKIP_REGULAR_EXPRESSION "consumer openvdb skipped")
endif()

# The README's example builds and runs: formula (8) at sigma_s 0.9, sigma_a 0.1 is 1 / 4.4 both ways;
# the light that entered (at most 64^2 sites x 200 steps) is in the volume, and some reached the centre.
lbl_value_test(examples.quickstart $<TARGET_FILE:lbl-quickstart> 0 REJECT "nan|inf"
    CHECKS "diffusion coefficient: ([0-9.]+) \\(formula 8\\)|0.2272725|0.2272735"
           "\\(formula 8\\), ([0-9.]+) \\(Green-Kubo\\)|0.2272725|0.2272735"
           "photons in the volume: ([0-9.e+]+)|1|819200" "site density at the centre: ([0-9.e+-]+)|1e-4|1")

# GLSL generation, checked with the glslang reference compiler.
find_package(Threads REQUIRED)
find_package(glslang CONFIG REQUIRED)
# Debian builds glslang without RTTI: UBSan's vptr check needs its classes' type information, so it
# is off in the targets that call glslang (the sanitize preset's other checks stay on).
set(LBL_GLSLANG_OPTIONS)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
    set(LBL_GLSLANG_OPTIONS -fno-sanitize=vptr)
endif()
add_executable(lbl-glsl-tests test_glsl.cpp)
target_link_libraries(lbl-glsl-tests PRIVATE lbl::lbl lbl_project_options lbl_catch_main lbl_eigenvalues
    glslang::glslang glslang::glslang-default-resource-limits)
target_compile_options(lbl-glsl-tests PRIVATE ${LBL_GLSLANG_OPTIONS})
lbl_discover_tests(lbl-glsl-tests TEST_PREFIX "glsl: ")

# The GL runtime on OSMesa: generated shaders run and match the CPU.
if(TARGET lbl::gl)
    add_executable(lbl-gl-tests test_gl.cpp test_gl_pruning.cpp test_gl_physical.cpp test_gl_index.cpp)
    target_link_libraries(lbl-gl-tests PRIVATE lbl::gl lbl_project_options lbl_catch_main
        glslang::glslang glslang::glslang-default-resource-limits lbl_kernels)
    target_compile_options(lbl-gl-tests PRIVATE ${LBL_GLSLANG_OPTIONS})
    lbl_discover_tests(lbl-gl-tests TEST_PREFIX "gl: ")
endif()

# lbl-cloud end to end, and its refusals of bad input.
if(TARGET lbl::openvdb AND TARGET lbl-cloud)
    add_executable(lbl-cloud-tool-tests test_cloud_tool.cpp)
    target_link_libraries(lbl-cloud-tool-tests PRIVATE lbl::openvdb lbl_project_options lbl_catch_main lbl_eigenvalues)
    target_compile_definitions(lbl-cloud-tool-tests PRIVATE LBL_CLOUD_TOOL="$<TARGET_FILE:lbl-cloud>"
        LBL_SHARED_DATA="${LBL_SHARED_DATA}")
    if(TARGET lbl::mpi)  # lbl-cloud runs under mpirun too
        target_compile_definitions(lbl-cloud-tool-tests PRIVATE LBL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    endif()
    # lbl-cloud is needed to run, not to compile: a dependency of the link alone, so that the test
    # file compiles beside lbl-cloud's (add_dependencies would hold it until lbl-cloud is linked).
    set_property(TARGET lbl-cloud-tool-tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:lbl-cloud>)
    lbl_discover_tests(lbl-cloud-tool-tests)
endif()

# Fuzz harnesses of the file readers: their seed and regression inputs replayed in every build.
add_subdirectory(fuzz)
