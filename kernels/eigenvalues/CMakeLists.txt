# lbl_eigenvalues: Eigen's eigensolvers, compiled once for everything that analyses a collision.
# Added after the examples: Ninja 1.11 starts ready jobs in the order build.ninja declares them,
# and this file is among lbl-cloud's shortest; before the tests and benchmarks, whose links all
# wait for it.
lbl_eigenvalues_library()
target_link_libraries(lbl_eigenvalues PRIVATE lbl_project_options)
