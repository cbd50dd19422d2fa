find_package(benchmark REQUIRED)

lbl_add_tool(lbl-bench SOURCES lbl_bench.cpp GL OPENVDB NO_CLI11 LIBS benchmark::benchmark)
# The CPU kernel benchmarks, once per instruction set of LBL_BENCH_ISAS where the build dispatches
# (only the registration functions global: lbl_isa_library), else once with the build's flags. Each
# set costs the build 80-100 s of a core, so by default the benchmarks are built for the widest set
# this machine runs alone, the one they run; "all" or a list (avx2,sse2) compares sets. Their one
# start-up code is Google Benchmark's stream anchor, a call into the library; the collisions
# are made when first used.
set(LBL_BENCH_ISAS "host" CACHE STRING "Instruction sets of lbl-bench's kernel benchmarks: host (this machine's widest), all, or a list such as avx2,sse2")
if(LBL_KERNEL_DISPATCH)
    lbl_kernel_isas(bench_isas "${LBL_BENCH_ISAS}")
    if(LBL_BENCH_ISAS STREQUAL "host")
        list(GET bench_isas 0 bench_isas)
    endif()
    set(built_sse2 0)
    set(built_avx2 0)
    set(built_avx512 0)
    foreach(isa IN LISTS bench_isas)
        lbl_isa_library(lbl_bench_${isa} ISA ${isa} KEEP "^lbl_bench_register_" ALLOW_STARTUP
            SOURCES lbl_bench_kernels.cpp LINK lbl_project_options benchmark::benchmark)
        target_compile_definitions(lbl_bench_${isa} PRIVATE LBL_BENCH_ISA=${isa})
        target_link_libraries(lbl-bench PRIVATE lbl_bench_${isa})
        set(built_${isa} 1)
    endforeach()
    target_compile_definitions(lbl-bench PRIVATE LBL_BENCH_DISPATCH=1 LBL_BENCH_SSE2=${built_sse2}
        LBL_BENCH_AVX2=${built_avx2} LBL_BENCH_AVX512=${built_avx512})
else()
    target_sources(lbl-bench PRIVATE lbl_bench_kernels.cpp)
endif()
# The pruning benchmarks read smoke.vdb where OpenVDB is found.
set(LBL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the sample volume files")
if(TARGET lbl::openvdb)
    target_compile_definitions(lbl-bench PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
endif()

# Each benchmark family once on a tiny lattice, so none of them can rot. No timing is checked.
add_test(NAME benchmarks.smoke COMMAND lbl-bench --smoke)
set_tests_properties(benchmarks.smoke PROPERTIES PASS_REGULAR_EXPRESSION "stream_only" FAIL_REGULAR_EXPRESSION "ERROR")

# The smokes below check the exit status and their numbers (tests/cli/expect_values.cmake: each
# regex may not hold a "|", the field separator;
# CHECK_<i> "<regex whose group is the number>|<low>|<high>"; NaN or a missing number fails).
set(LBL_EXPECT_VALUES ${PROJECT_SOURCE_DIR}/tests/cli/expect_values.cmake)
set(LBL_NUMBER "([0-9.e+-]+)")

# Error against run time: the lattice and finite differences against exact solutions (docs/accuracy.md).
# Deterministic; the bounds are about twice what the quick sizes reach (d1q2 6.7e-5 and 9.4e-4,
# d3q19 0.0073, the lighting's finest residual 9.9e-5 from the converged field).
lbl_add_tool(lbl-accuracy SOURCES lbl_accuracy.cpp KERNELS)
add_test(NAME benchmarks.accuracy_smoke COMMAND ${CMAKE_COMMAND} -DSTATUS=0 -DREJECT=nan -DCHECKS=4
    "-DCHECK_1=lbl_rho0\\.5 n=256 L2 ${LBL_NUMBER}|0|1.5e-4"
    "-DCHECK_2=lbl_rho0\\.8 n=256 L2 ${LBL_NUMBER}|0|2e-3"
    "-DCHECK_3=lbl_d3q19 n=32 L2 ${LBL_NUMBER}|0|0.015"
    "-DCHECK_4=finest: residual [0-9.e+-]+ \\(step [0-9]+, [0-9.]+ s\\) estimated [0-9.e+-]+, true L1 ${LBL_NUMBER}|0|2e-4"
    "-DCOMMAND=$<TARGET_FILE:lbl-accuracy>;--quick;--threads;1;--output;${CMAKE_CURRENT_BINARY_DIR}/accuracy-smoke"
    -P ${LBL_EXPECT_VALUES})

# The slab against Monte Carlo and discrete ordinates over tau x albedo x g (docs/validation.md).
# The tool exits 1 when a lattice solve fails or does not converge; the physical model's errors stay
# within the full table's (0.0146 / 0.0134 on D3Q27, 0.0212 / 0.0155 on D3Q19), Monte Carlo within
# 3 standard errors on every row.
lbl_add_tool(lbl-slab-table SOURCES lbl_slab_table.cpp LIBS lbl_slab)
add_test(NAME benchmarks.slab_table_smoke COMMAND ${CMAKE_COMMAND} -DSTATUS=0 -DREJECT=failed|nan -DCHECKS=4
    "-DREGEX=MC within 3 standard errors of exact \\(R and T\\): 4 of 4 rows"
    "-DCHECK_1=D3Q27 .R - exact. max ${LBL_NUMBER}|0|0.015"
    "-DCHECK_2=D3Q27 .R - exact. max [0-9.e+-]+ mean [0-9.e+-]+, .T - exact. max ${LBL_NUMBER}|0|0.015"
    "-DCHECK_3=D3Q19 .R - exact. max ${LBL_NUMBER}|0|0.022"
    "-DCHECK_4=D3Q19 .R - exact. max [0-9.e+-]+ mean [0-9.e+-]+, .T - exact. max ${LBL_NUMBER}|0|0.022"
    "-DCOMMAND=$<TARGET_FILE:lbl-slab-table>;--quick;--threads;1;--output;${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.csv;--markdown;${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.md"
    -P ${LBL_EXPECT_VALUES})

# The default cloud: lbl (each model) and Monte Carlo at equal time against a converged Monte Carlo image (docs/validation.md).
# The tool exits 1 on a non-finite error or unconverged lighting. The reference gets a time budget,
# so its noise (about 0.01 here) moves with the machine: the physical model's relative MSE (0.012)
# is held to 0.05, which lighting that is wrong (dark, NaN) exceeds by far.
lbl_add_tool(lbl-equal-time SOURCES lbl_equal_time.cpp KERNELS)
add_test(NAME benchmarks.equal_time_smoke COMMAND ${CMAKE_COMMAND} -DSTATUS=0 -DREJECT=nan -DCHECKS=2
    "-DREGEX=equal-time summary: done"
    "-DCHECK_1=lbl physical-d3q27 single\\+multiple +tolerance [0-9.e+-]+ +[0-9]+ steps +[0-9.]+ s: relative MSE ${LBL_NUMBER}|0|0.05"
    "-DCHECK_2=lbl physical-d3q19 single\\+multiple +tolerance [0-9.e+-]+ +[0-9]+ steps +[0-9.]+ s: relative MSE ${LBL_NUMBER}|0|0.05"
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--threads;1;--output;${CMAKE_CURRENT_BINARY_DIR}/equal-time-smoke.csv"
    -P ${LBL_EXPECT_VALUES})
# The study tools' outputs: a bad one refused before the study (exit 2), a failed write named with
# the system's reason (exit 1; once "done" with exit 0 on a full disk), --quick keeps what is given.
set(LBL_EXPECT ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/a-file "")
add_test(NAME benchmarks.equal_time_images_file COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=--images .*a-file: it is a file, not a folder"
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--images;${CMAKE_CURRENT_BINARY_DIR}/a-file" -P ${LBL_EXPECT})
add_test(NAME benchmarks.slab_table_output_under_file COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=--output .*a-file/x.csv: cannot write: .*a-file is a file, not a directory"
    "-DCOMMAND=$<TARGET_FILE:lbl-slab-table>;--quick;--output;${CMAKE_CURRENT_BINARY_DIR}/a-file/x.csv" -P ${LBL_EXPECT})
if(EXISTS /dev/full)
    add_test(NAME benchmarks.slab_table_full_disk COMMAND ${CMAKE_COMMAND} -DSTATUS=1
        "-DREGEX=/dev/full: cannot write: No space left on device"
        "-DCOMMAND=$<TARGET_FILE:lbl-slab-table>;--quick;--tau;0.5;--g;0;--photons;1000;--output;/dev/full" -P ${LBL_EXPECT})
endif()
# A medium whose Monte Carlo paths outlast any budget is refused once the reference's first pass
# runs past twice its time (it ran for minutes); a model's range is checked before the reference.
add_test(NAME benchmarks.equal_time_thick_medium COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=the Monte Carlo reference's paths outlast its time: [0-9]+ of 12288 in its first pass were cut"
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--models;physical;--sigma-s;1e6;--sigma-a;0;--reference-seconds;0.5;--threads;1"
    -P ${LBL_EXPECT})
set_tests_properties(benchmarks.equal_time_thick_medium PROPERTIES TIMEOUT 20)
add_test(NAME benchmarks.equal_time_model_range_first COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=the seed run \\(--models seed\\): sigma_s = 5 is outside" "-DREJECT=reference: Monte Carlo"
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--sigma-s;5;--threads;1" -P ${LBL_EXPECT})
add_test(NAME benchmarks.equal_time_huge_image COMMAND ${CMAKE_COMMAND} -DSTATUS=2
    "-DREGEX=a 100000 x 100000 image needs [0-9.]+ [GTP]B" "-DREJECT=reference: Monte Carlo"
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--width;100000;--height;100000;--threads;1" -P ${LBL_EXPECT})
add_test(NAME benchmarks.equal_time_quick_size COMMAND ${CMAKE_COMMAND} -DSTATUS=0 "-DREGEX=cloud 8\\^3, "
    "-DCOMMAND=$<TARGET_FILE:lbl-equal-time>;--quick;--size;8;--no-full-size;--threads;1" -P ${LBL_EXPECT})

# Time stepping over MPI ranks, the scaling study of docs/scaling.md; smoke: 2 ranks, a tiny lattice.
if(TARGET lbl::mpi)
    lbl_add_tool(lbl-mpi-scaling SOURCES lbl_mpi_scaling.cpp LIBS lbl::mpi)
    add_test(NAME benchmarks.mpi_scaling_smoke COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
        ${MPIEXEC_PREFLAGS} $<TARGET_FILE:lbl-mpi-scaling> --size 12 --steps 2 --threads 1 ${MPIEXEC_POSTFLAGS})
    set_tests_properties(benchmarks.mpi_scaling_smoke PROPERTIES PROCESSORS 2
        PASS_REGULAR_EXPRESSION "ranks=2 .* dims=1x1x2 block=12x12x6 .* halo_bytes_per_step=5760 "
        ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none;ASAN_OPTIONS=detect_leaks=0")
endif()
