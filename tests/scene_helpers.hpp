#pragma once
// Running a scene's CPU kernel from the compiled table for a number of steps.
#include <vector>

#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/kernel.hpp>

namespace lbl::test {

/// The fluence after `steps` steps of the scene's CPU kernel on `device` (its instruction set),
/// storing `storage`, with `inflow` (nullptr: the kernel's for the scene's sun and sky) and `source`.
inline std::vector<float> fluence_after(const scene::Scene& sc, int steps, scene::Device device = scene::Device::cpu(),
                                        scene::Storage storage = scene::Storage::float32,
                                        const std::vector<double>* inflow = nullptr, const Source* source = nullptr) {
    const scene::KernelTable table = kernels::lbl_kernels();
    const auto kernel = table.make(scene::choose_kernel(sc, scene::BackendKind::cpu), sc, sc.medium, device);
    const auto stepper = kernel->stepper(inflow ? *inflow : kernel->inflow(sc.sun, sc.sky), source, storage);
    stepper->advance(steps);
    std::vector<float> out;
    stepper->fluence(out);
    return out;
}

}  // namespace lbl::test
