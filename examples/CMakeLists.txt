find_package(CLI11 REQUIRED)

add_executable(lbl-diffusion lbl_diffusion.cpp)
target_link_libraries(lbl-diffusion PRIVATE lbl::lbl lbl_project_options CLI11::CLI11)
if(TARGET lbl::gl)
    target_link_libraries(lbl-diffusion PRIVATE lbl::gl)
    target_compile_definitions(lbl-diffusion PRIVATE LBL_WITH_GL=1)
endif()

add_executable(lbl-phase lbl_phase.cpp)
target_link_libraries(lbl-phase PRIVATE lbl::lbl lbl_project_options CLI11::CLI11)

add_executable(lbl-stability lbl_stability.cpp)
target_link_libraries(lbl-stability PRIVATE lbl::lbl lbl_project_options CLI11::CLI11)

add_executable(lbl-slab lbl_slab.cpp)
target_link_libraries(lbl-slab PRIVATE lbl::lbl lbl_project_options CLI11::CLI11)

install(TARGETS lbl-diffusion lbl-phase lbl-stability lbl-slab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(lbl-quickstart quickstart.cpp)
target_link_libraries(lbl-quickstart PRIVATE lbl::lbl lbl_project_options)

# The main job: a cloud lit end to end. OpenVDB, where found, adds .vdb input and output.
add_executable(lbl-cloud lbl_cloud.cpp cloud_volume.cpp cloud_image.cpp)
target_link_libraries(lbl-cloud PRIVATE lbl::lbl lbl_project_options CLI11::CLI11 lbl_kernels_cpu)
if(TARGET lbl::gl)
    target_link_libraries(lbl-cloud PRIVATE lbl::gl lbl_kernels_gl)
    target_compile_definitions(lbl-cloud PRIVATE LBL_WITH_GL=1)
endif()
if(TARGET lbl::openvdb)
    target_link_libraries(lbl-cloud PRIVATE lbl::openvdb)
    target_compile_definitions(lbl-cloud PRIVATE LBL_WITH_OPENVDB=1)
endif()
install(TARGETS lbl-cloud RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
