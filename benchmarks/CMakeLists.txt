find_package(benchmark REQUIRED)

lbl_add_tool(lbl-bench SOURCES lbl_bench.cpp GL OPENVDB NO_CLI11 LIBS benchmark::benchmark)
# The pruning benchmarks read smoke.vdb where OpenVDB is found.
set(LBL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the sample volume files")
if(TARGET lbl::openvdb)
    target_compile_definitions(lbl-bench PRIVATE LBL_SHARED_DATA="${LBL_SHARED_DATA}")
endif()

# Each benchmark family once on a tiny lattice, so none of them can rot. No timing is checked.
add_test(NAME benchmarks.smoke COMMAND lbl-bench --smoke)
set_tests_properties(benchmarks.smoke PROPERTIES PASS_REGULAR_EXPRESSION "stream_only" FAIL_REGULAR_EXPRESSION "ERROR")

# Error against run time: the lattice and finite differences against exact solutions (docs/accuracy.md).
lbl_add_tool(lbl-accuracy SOURCES lbl_accuracy.cpp KERNELS)
add_test(NAME benchmarks.accuracy_smoke COMMAND lbl-accuracy --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/accuracy-smoke)
set_tests_properties(benchmarks.accuracy_smoke PROPERTIES PASS_REGULAR_EXPRESSION "lighting summary")

# The slab against Monte Carlo and discrete ordinates over tau x albedo x g (docs/validation.md).
lbl_add_tool(lbl-slab-table SOURCES lbl_slab_table.cpp)
add_test(NAME benchmarks.slab_table_smoke COMMAND lbl-slab-table --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.csv
    --markdown ${CMAKE_CURRENT_BINARY_DIR}/slab-table-smoke.md)
set_tests_properties(benchmarks.slab_table_smoke PROPERTIES PASS_REGULAR_EXPRESSION "slab table summary")

# The default cloud: lbl (each model) and Monte Carlo at equal time against a converged Monte Carlo image (docs/validation.md).
lbl_add_tool(lbl-equal-time SOURCES lbl_equal_time.cpp KERNELS)
add_test(NAME benchmarks.equal_time_smoke COMMAND lbl-equal-time --quick --threads 1 --output ${CMAKE_CURRENT_BINARY_DIR}/equal-time-smoke.csv)
set_tests_properties(benchmarks.equal_time_smoke PROPERTIES PASS_REGULAR_EXPRESSION "equal-time summary")
