#pragma once
// The diffusion of a collision measured from a pulse (analysis/diffusion.hpp),
// stepped on the CPU.
#include "lbl/analysis/diffusion.hpp"
#include "lbl/backend/cpu/stream_collide.hpp"

namespace lbl::cpu {

/// analysis::measure_diffusion, its steps cpu::stream_collide's.
template <Layout L, std::floating_point T, Collision C>
analysis::PulseMeasurement measure_diffusion(const C& collision, Extents extents, long long t1, long long t2) {
    return analysis::measure_diffusion<L, T>(collision, extents, t1, t2, [&](auto& lattice, long long steps) {
        for (long long t = 0; t < steps; ++t) cpu::stream_collide(lattice, collision);
    });
}

}  // namespace lbl::cpu
