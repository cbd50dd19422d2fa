// Uses lbl as an installed package: a small lit cube diffusing light.
#include <cmath>
#include <cstdio>

#include <lbl/lattice.hpp>

int main() {
    using namespace lbl;
    const collision::SeedIsotropic<D3Q19> collision({.sigma_s = 0.9, .sigma_a = 0.1});
    Lattice<D3Q19, layout::SoA, float> lattice({16, 16, 16});
    lattice.fill(1.0f / 19.0f);
    const double before = lattice.total();
    for (int t = 0; t < 20; ++t) cpu::stream_collide(lattice, collision);
    const double drift = std::abs(lattice.total() - before) / before;
    const double d = analysis::diffusion_formula(collision);
    if (drift > 1e-5 || std::abs(analysis::diffusion_numeric(collision) - d) > 1e-9) return 1;
    std::printf("consumer ok: D=%.6f drift=%.1e\n", d, drift);
    return 0;
}
