#pragma once
// A plane-parallel slab on the lattice: 1 x 1 x n sites, periodic in x and y,
// open in z. Periodic across with one site per row is exactly a slab infinite
// in x and y: every direction's neighbour across is the site itself, so only
// the z column matters. Collimated light enters through z = 0 along +z (unit
// inflow per step); at steady state the outflow through each z face over the
// inflow is the slab's reflectance and transmittance (analysis/flux.hpp).
#include <cstddef>

#include "lbl/analysis/flux.hpp"
#include "lbl/analysis/guard.hpp"
#include "lbl/backend/cpu/stepper.hpp"
#include "lbl/core/lattice.hpp"
#include "lbl/scene/steady_state.hpp"

namespace lbl::scene {

struct SlabResult {
    double reflectance = 0.0;    ///< outflow through z = 0 / inflow
    double transmittance = 0.0;  ///< outflow through z = n / inflow
    double absorbed = 0.0;       ///< removed by the collision / inflow
    SteadyStateReport report;
};

/// The slab's steady state for a D3Q19 collision over `cells` sites in z, in double.
template <Collision C>
SlabResult slab_steady_state(const C& collision, long long cells, SteadyStateSettings settings = {}) {
    using D = typename C::descriptor;
    require_positive("cells", cells);
    Boundaries b;
    b.axis[2] = BoundaryKind::open;
    const Extents e{1, 1, cells};
    Lattice<D, layout::SoA, double> lattice(e, b);
    int normal = -1;  // the +z direction
    for (int i = 0; i < D::q; ++i)
        if (D::c[i][0] == 0 && D::c[i][1] == 0 && D::c[i][2] == 1) normal = i;
    lattice.set_inflow(normal, 1.0);
    std::array<double, D::q> inflow{};
    inflow[static_cast<std::size_t>(normal)] = 1.0;
    settings.guard.inflow_per_step = analysis::inflow_per_step<D>(e, b, inflow);
    // Nothing reaches the far face before one crossing.
    settings.min_steps = std::max(settings.min_steps, std::min(settings.max_steps, 2 * cells + 2));
    cpu::Stepper<cpu::scalar, decltype(lattice), C> stepper(lattice, collision);
    SlabResult r;
    r.report = iterate_to_steady_state(stepper, settings, "slab");
    const auto flux = analysis::flux_balance(lattice, collision);
    r.reflectance = flux.outflow_face[analysis::face_index(2, false)] / flux.inflow;
    r.transmittance = flux.outflow_face[analysis::face_index(2, true)] / flux.inflow;
    r.absorbed = flux.absorbed / flux.inflow;
    return r;
}

}  // namespace lbl::scene
