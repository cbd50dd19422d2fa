// Uses lbl::gl as an installed package: the generated compute shader (with the
// installed shader templates) steps a small D3Q19 lattice on OSMesa as the CPU does.
// The isotropic collision: every collision fills the same template, and the HG
// one, checked in the tree's GL tests, takes three times as long to compile.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include <lbl/backend/gl/context.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#include <lbl/lattice.hpp>

int main() {
    using namespace lbl;
    try {
        const collision::SeedIsotropic<D3Q19> collision({0.9, 0.1});
        using Lat = Lattice<D3Q19, layout::SoA, float>;
        const Extents e{10, 8, 6};
        Lat cpu(e, Boundaries::open());
        // Uneven populations and inflow, so that streaming and the open faces show.
        for (std::size_t s = 0; s < cpu.sites(); ++s)
            for (int i = 0; i < Lat::q; ++i) cpu(s, i) = 0.01f + 0.001f * float((s * 7 + std::size_t(i) * 13) % 31);
        for (int i = 0; i < Lat::q; ++i) cpu.set_inflow(i, 0.02 * (i + 1));

        const gl::Context context = gl::Context::osmesa();
        gl::Solver<layout::SoA, collision::SeedIsotropic<D3Q19>> gpu(context, collision, cpu);
        const int steps = 10;
        for (int t = 0; t < steps; ++t) cpu::stream_collide(cpu, collision);
        gpu.step(steps);
        Lat back(e, Boundaries::open());
        gpu.download(back);

        double worst = 0.0;
        for (std::size_t s = 0; s < cpu.sites(); ++s)
            for (int i = 0; i < Lat::q; ++i) worst = std::max(worst, std::abs(double(back(s, i)) - double(cpu(s, i))));
        if (!(worst < 1e-5)) {
            std::printf("consumer gl: GL and CPU differ by %.3e after %d steps\n", worst, steps);
            return 1;
        }
        std::printf("consumer gl ok: %d D3Q19 steps on %s, max difference %.1e\n", steps, context.renderer().c_str(),
                    worst);
        return 0;
    } catch (const std::exception& e) {
        std::printf("consumer gl: %s\n", e.what());
        return 1;
    }
}
