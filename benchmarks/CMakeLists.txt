find_package(benchmark REQUIRED)

add_executable(lbl-bench lbl_bench.cpp)
target_link_libraries(lbl-bench PRIVATE lbl::lbl lbl_project_options benchmark::benchmark)
if(TARGET lbl::gl)
    target_link_libraries(lbl-bench PRIVATE lbl::gl)
    target_compile_definitions(lbl-bench PRIVATE LBL_WITH_GL=1)
endif()

# Each benchmark family once on a tiny lattice, so none of them can rot. No timing is checked.
add_test(NAME benchmarks.smoke COMMAND lbl-bench --smoke)
set_tests_properties(benchmarks.smoke PROPERTIES PASS_REGULAR_EXPRESSION "stream_only" FAIL_REGULAR_EXPRESSION "ERROR")
