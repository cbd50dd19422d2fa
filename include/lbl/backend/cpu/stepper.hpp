#pragma once
// A CPU lattice as a scene::SteppingLattice: advance n steps, read the site densities.
#include <type_traits>
#include <vector>

#include "lbl/backend/cpu/stream_collide.hpp"

namespace lbl::cpu {

template <class Exec, class Lat, class C, class Density = UniformDensity>
class LatticeStepper {
public:
    LatticeStepper(Lat& lattice, const C& collision, const Density& density = {})
        : lattice_(&lattice), collision_(collision), density_(&density) {}

    void advance(long long steps) {
        for (long long t = 0; t < steps; ++t) stream_collide<Exec>(*lattice_, collision_, *density_);
    }
    /// Population count per site, sum_i f_i: conserved by the streaming, what the residual and
    /// the run-time guard watch.
    void density(std::vector<float>& rho) const { lattice_->site_densities(rho); }
    /// Light density per site as the renderer needs it (collision.hpp's fluence_weights).
    void fluence(std::vector<float>& rho) const { lattice_->site_densities(rho, fluence_weights<C>); }
    /// The fluence by direction, site-major: per site, q values that sum to its fluence.
    template <class A>
    void directional_fluence(std::vector<float, A>& out, std::span<const int> directions = {}) const {
        lattice_->site_directions(out, fluence_weights<C>, directions);
    }
    [[nodiscard]] std::size_t sites() const { return lattice_->sites(); }
    [[nodiscard]] Extents extents() const { return lattice_->extents(); }
    /// Half is stored stochastically rounded (stream_collide.hpp).
    [[nodiscard]] bool rounds_stochastically() const { return std::is_same_v<typename Lat::value_type, half>; }
    [[nodiscard]] Lat& lattice() { return *lattice_; }

private:
    Lat* lattice_;
    C collision_;
    const Density* density_;
};

}  // namespace lbl::cpu
