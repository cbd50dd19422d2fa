# lbl_kernels: every scene kernel of the backends this build has, for our tools and tests, by one
# lbl_add_kernels. Their own directory, added first, because Ninja 1.11 starts ready jobs in the
# order build.ninja declares them: the kernels' files, the longest of a build of lbl-cloud (the
# baseline's CPU kernels, the widest set's, the GL kernels'), start first and the programs' own
# files fill the other cores, instead of one kernel file finishing alone. The eigensolvers'
# library (eigenvalues/) comes after the examples.
set(backends cpu)
if(TARGET lbl::gl)
    list(APPEND backends gl)
endif()
lbl_add_kernels(lbl_kernels BACKENDS ${backends} LINK lbl_project_options)
