# lbl_eigenvalues: Eigen's eigensolvers, compiled once for everything that analyses a collision.
# lbl_kernels: every scene kernel of the backends this build has, for our tools
# and tests, by one lbl_add_kernels so the CPU and GL kernels share one
# precompiled header. Their own directory, added last, because Ninja 1.11 starts
# ready jobs in the order build.ninja declares them, directory by directory: a
# program's own files, the longest (OpenVDB, CLI11), then start first and the
# kernels fill the other cores instead of leaving one file to finish alone.
lbl_eigenvalues_library()
target_link_libraries(lbl_eigenvalues PRIVATE lbl_project_options)
set(backends cpu)
if(TARGET lbl::gl)
    list(APPEND backends gl)
endif()
lbl_add_kernels(lbl_kernels BACKENDS ${backends} LINK lbl_project_options)
