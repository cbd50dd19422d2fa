// The README's example: light diffusing through a cloud-like medium.
#include <cstdio>

#include <lbl/lattice.hpp>

int main() {
    using namespace lbl;
    // The seed's isotropic D3Q19 model: per-step scattering and absorption.
    const collision::SeedIsotropic<D3Q19> collision({.sigma_s = 0.9, .sigma_a = 0.1});

    // 64^3 sites, float populations in structure-of-arrays layout, open faces.
    Lattice<D3Q19, layout::SoA, float> lattice({64, 64, 64}, Boundaries::open());
    lattice.set_inflow(5, 1.0);  // light entering through z = 0 in direction +z

    for (int step = 0; step < 200; ++step) cpu::stream_collide(lattice, collision);

    std::printf("photons in the volume: %.1f\n", lattice.total());
    std::printf("site density at the centre: %.4f\n", lattice.site_density(lattice.site(32, 32, 32)));
    std::printf("diffusion coefficient: %.6f (formula 8), %.6f (Green-Kubo)\n", analysis::diffusion_formula(collision),
                analysis::diffusion_numeric(collision));
}
