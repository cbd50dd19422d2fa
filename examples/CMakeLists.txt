lbl_add_tool(lbl-diffusion SOURCES lbl_diffusion.cpp GL INSTALL)
lbl_add_tool(lbl-phase SOURCES lbl_phase.cpp INSTALL)
lbl_add_tool(lbl-stability SOURCES lbl_stability.cpp INSTALL)
lbl_add_tool(lbl-slab SOURCES lbl_slab.cpp INSTALL LIBS lbl_slab)

lbl_add_tool(lbl-quickstart SOURCES quickstart.cpp NO_CLI11)

# The main job: a cloud lit end to end. OpenVDB, where found, adds .vdb input and output; MPI
# runs it over ranks under mpirun (cloud_mpi.cpp).
lbl_add_tool(lbl-cloud SOURCES cloud_volume.cpp cloud_image.cpp cloud_light.cpp ONE_SHOT cloud_vdb.cpp cloud_run.cpp MAIN lbl_cloud.cpp cloud_options.cpp
    MPI_SOURCES cloud_mpi.cpp GL OPENVDB KERNELS INSTALL)
