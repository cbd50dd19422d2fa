find_package(benchmark REQUIRED)

add_executable(lbl-bench lbl_bench.cpp)
target_link_libraries(lbl-bench PRIVATE lbl::lbl lbl_project_options benchmark::benchmark)
if(TARGET lbl::gl)
    target_link_libraries(lbl-bench PRIVATE lbl::gl)
    target_compile_definitions(lbl-bench PRIVATE LBL_WITH_GL=1)
endif()
# The pruning benchmarks read smoke.vdb where OpenVDB is found.
set(LBL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the sample volume files")
if(TARGET lbl::openvdb)
    target_link_libraries(lbl-bench PRIVATE lbl::openvdb)
    target_compile_definitions(lbl-bench PRIVATE LBL_WITH_OPENVDB=1 LBL_SHARED_DATA="${LBL_SHARED_DATA}")
endif()

# Each benchmark family once on a tiny lattice, so none of them can rot. No timing is checked.
add_test(NAME benchmarks.smoke COMMAND lbl-bench --smoke)
set_tests_properties(benchmarks.smoke PROPERTIES PASS_REGULAR_EXPRESSION "stream_only" FAIL_REGULAR_EXPRESSION "ERROR")

# Error against run time: the lattice and finite differences against exact solutions (docs/accuracy.md).
find_package(CLI11 REQUIRED)
add_executable(lbl-accuracy lbl_accuracy.cpp)
target_link_libraries(lbl-accuracy PRIVATE lbl::lbl lbl_project_options CLI11::CLI11 lbl_kernels_cpu)
add_test(NAME benchmarks.accuracy_smoke COMMAND lbl-accuracy --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/accuracy-smoke)
set_tests_properties(benchmarks.accuracy_smoke PROPERTIES PASS_REGULAR_EXPRESSION "lighting summary")

# The slab against Monte Carlo and discrete ordinates over tau x albedo x g (docs/validation.md).
add_executable(lbl-slab-table lbl_slab_table.cpp)
target_link_libraries(lbl-slab-table PRIVATE lbl::lbl lbl_project_options CLI11::CLI11)
add_test(NAME benchmarks.slab_table_smoke COMMAND lbl-slab-table --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.csv
    --markdown ${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.md)
set_tests_properties(benchmarks.slab_table_smoke PROPERTIES PASS_REGULAR_EXPRESSION "slab table summary")

# The default cloud: lbl (each model) and Monte Carlo at equal time against a converged Monte Carlo image (docs/validation.md).
add_executable(lbl-equal-time lbl_equal_time.cpp)
target_link_libraries(lbl-equal-time PRIVATE lbl::lbl lbl_project_options CLI11::CLI11 lbl_kernels_cpu)
add_test(NAME benchmarks.equal_time_smoke COMMAND lbl-equal-time --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/equal-time-smoke.csv)
set_tests_properties(benchmarks.equal_time_smoke PROPERTIES PASS_REGULAR_EXPRESSION "equal-time summary")
