# lbl_slab: the slab's steady states (lbl/problems/slab.hpp's LBL_SLAB_STATES), compiled once for the
# slab tools and the tests that solve slabs, which link it and get LBL_SLAB_EXTERN.
add_library(lbl_slab STATIC slab_states.cpp)
target_link_libraries(lbl_slab PUBLIC lbl::lbl lbl_eigenvalues PRIVATE lbl_project_options)
target_compile_definitions(lbl_slab INTERFACE LBL_SLAB_EXTERN)
