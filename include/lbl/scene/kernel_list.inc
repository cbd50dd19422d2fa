// The scene kernels lbl compiles: the single list that the run-time choice
// (scene/kernel.hpp), the kernel table and the CMake function lbl_add_kernels
// (cmake/lblKernels.cmake) all read. One line a kernel:
//   LBL_KERNEL(backend, lattice, collision, rest, density)
// rest: `rest` keeps the rest direction (the seed model with absorption),
// `norest` leaves it out. Dropped, for measuring no gain: a density-free
// homogeneous kernel (1.00-1.05, docs/performance.md) and, on the CPU, the
// field kernel without the empty-block mask (a full mask is the same work).
LBL_KERNEL(cpu, d3q19, seed_isotropic, rest, masked)
LBL_KERNEL(cpu, d3q19, seed_isotropic, norest, masked)
LBL_KERNEL(cpu, d3q19, seed_henyey_greenstein, rest, masked)
LBL_KERNEL(cpu, d3q19, seed_henyey_greenstein, norest, masked)
LBL_KERNEL(cpu, d3q19, seed_uncollided, norest, masked)
LBL_KERNEL(cpu, d3q19, physical_isotropic, norest, masked)
LBL_KERNEL(cpu, d3q19, physical_henyey_greenstein, norest, masked)
LBL_KERNEL(cpu, d3q27, physical_isotropic, norest, masked)
LBL_KERNEL(cpu, d3q27, physical_henyey_greenstein, norest, masked)
LBL_KERNEL(gl, d3q19, seed_isotropic, rest, field)
LBL_KERNEL(gl, d3q19, seed_isotropic, norest, field)
LBL_KERNEL(gl, d3q19, seed_henyey_greenstein, rest, field)
LBL_KERNEL(gl, d3q19, seed_henyey_greenstein, norest, field)
LBL_KERNEL(gl, d3q19, seed_uncollided, norest, field)
LBL_KERNEL(gl, d3q19, physical_isotropic, norest, field)
LBL_KERNEL(gl, d3q19, physical_henyey_greenstein, norest, field)
LBL_KERNEL(gl, d3q27, physical_isotropic, norest, field)
LBL_KERNEL(gl, d3q27, physical_henyey_greenstein, norest, field)
