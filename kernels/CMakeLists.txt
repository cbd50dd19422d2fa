# lbl_kernels: every scene kernel of the backends this build has, for our tools and tests, by one
# lbl_add_kernels; lbl_eigenvalues: Eigen's eigensolvers, compiled once for everything that
# analyses a collision. Their own directory, added first, because Ninja 1.11 starts ready jobs in
# the order build.ninja declares them: the kernels' files, the longest of a build of lbl-cloud
# (the baseline's CPU kernels, then the widest set's), start first and the programs' own files
# fill the other cores, instead of one kernel file finishing alone.
set(backends cpu)
if(TARGET lbl::gl)
    list(APPEND backends gl)
endif()
lbl_add_kernels(lbl_kernels BACKENDS ${backends} LINK lbl_project_options)
target_link_libraries(lbl_eigenvalues PRIVATE lbl_project_options)
