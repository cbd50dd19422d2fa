#pragma once
// The CPU scene stepper and sweeper for one instruction set, for a file built for it:
// lbl_add_kernels (cmake/lblKernels.cmake) compiles one such file per
// instruction set and kernel group with that set's flags, and keeps only
// new_scene_stepper and new_scene_sweeper global in its object, so that no inline function compiled
// there for a wider set can stand in for the one the rest of the program uses.
#include "lbl/backend/cpu/scene_backend.hpp"

namespace lbl::cpu {

/// xsimd's architecture for an instruction set wider than the baseline (SSE2's stepper is the
/// kernel file's own, scene_backend.hpp).
template <Isa I>
struct isa_arch;
template <>
struct isa_arch<Isa::avx2> {
    using type = xsimd::fma3<xsimd::avx2>;
};
template <>
struct isa_arch<Isa::avx512> {
    using type = xsimd::avx512bw;
};

template <Isa I, class C, class Density, PopulationType T>
scene::SceneStepper* new_scene_stepper(const StepperRequest<C, Density>& r) {
    static_assert(I == this_file_isa, "a stepper for an instruction set is built in a file compiled for it");
    using Exec = simd_on<typename isa_arch<I>::type>;
    return new KernelStepper<typename C::descriptor, C, Density, Exec, T>(r.extents, r.collision, r.density, r.inflow,
                                                                          r.source);
}

template <Isa I, class C, class Density>
scene::SceneSweeper* new_scene_sweeper(const StepperRequest<C, Density>& r, int block,
                                       const DiffusionByDensity& diffusion) {
    static_assert(I == this_file_isa, "a sweeper for an instruction set is built in a file compiled for it");
    using Exec = simd_on<typename isa_arch<I>::type>;
    return new Sweeper<typename C::descriptor, C, Density, Exec>(r.extents, Boundaries::open(), r.collision, r.density,
                                                                 r.inflow, r.source, block, diffusion);
}

}  // namespace lbl::cpu

// The stepper of a kernel (kernel_list.inc's tokens K...) for instruction set `isa`, storing `storage`,
// and its sweeper, as lbl_add_kernels instantiates them in a file built for that set.
#define LBL_CPU_STEPPER(isa, storage, ...)                                                   \
    template lbl::scene::SceneStepper*                                                       \
    lbl::cpu::new_scene_stepper<lbl::cpu::Isa::isa, LBL_KERNEL_TYPES(__VA_ARGS__), storage>( \
        const lbl::cpu::StepperRequest<LBL_KERNEL_TYPES(__VA_ARGS__)>&);
#define LBL_CPU_SWEEPER(isa, ...)                                                                                      \
    template lbl::scene::SceneSweeper* lbl::cpu::new_scene_sweeper<lbl::cpu::Isa::isa, LBL_KERNEL_TYPES(__VA_ARGS__)>( \
        const lbl::cpu::StepperRequest<LBL_KERNEL_TYPES(__VA_ARGS__)>&, int, const lbl::cpu::DiffusionByDensity&);
