#pragma once
// The photon budget of one step of a lattice with open faces, each term
// measured on its own: what enters through the faces (the inflow times the
// sites it reaches), what leaves (the post-collision populations pointing out
// of the lattice), and what the collision removes (site by site, applied to the
// streamed populations). At steady state inflow = outflow + absorbed.
// Inflow and outflow are also split by face (-x, +x, -y, +y, -z, +z): a slab's
// reflectance is what leaves through the lit face over what enters, its
// transmittance what leaves through the far face. A population that crosses an
// edge or corner (two or three open faces at once) is shared equally among them,
// so the faces sum to the totals.
#include <array>
#include <type_traits>

#include "lbl/collision/collision.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/populations/population_lattice.hpp"

namespace lbl::analysis {

struct FluxBalance {
    double inflow = 0.0;                   ///< per step
    double outflow = 0.0;                  ///< per step
    double absorbed = 0.0;                 ///< per step
    double total = 0.0;                    ///< photons in the lattice
    std::array<double, 6> inflow_face{};   ///< per step, by face: face_index(axis, side)
    std::array<double, 6> outflow_face{};  ///< per step, by face: face_index(axis, side)

    /// inflow - outflow - absorbed: the change of the total per step.
    [[nodiscard]] double imbalance() const { return inflow - outflow - absorbed; }
};

/// Index of a face in FluxBalance's per-face arrays: 2 axis for the low side, 2 axis + 1 for the high one.
constexpr int face_index(int axis, bool high) { return 2 * axis + (high ? 1 : 0); }

/// The budget of the step that follows the lattice's current state (in place: after an even step count).
template <class Lat, Collision C, class Density = UniformDensity>
FluxBalance flux_balance(const Lat& lattice, const C& collision, const Density& density = {}) {
    using D = typename Lat::descriptor;
    constexpr int q = D::q;
    const Extents& e = lattice.extents();
    const Boundaries& b = lattice.boundaries();
    FluxBalance r;
    auto outside = [&](const std::array<long long, 3>& p, int a) { return p[a] < 0 || p[a] >= e[a]; };
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const std::size_t s = e.site(x, y, z);
                std::array<double, q> g{};
                for (int i = 0; i < q; ++i) {
                    const double f = static_cast<double>(lattice(s, i));
                    r.total += f;
                    // Leaving: the neighbour downstream is past an open face.
                    std::array<long long, 3> down{x, y, z}, up{x, y, z};
                    for (int a = 0; a < D::d; ++a) {
                        down[a] += D::c[i][a];
                        up[a] -= D::c[i][a];
                    }
                    bool leaves = false, enters = false;
                    std::array<int, 3> out_faces{}, in_faces{};
                    int n_out = 0, n_in = 0;
                    for (int a = 0; a < 3; ++a) {
                        if (b.is_periodic(a)) {
                            down[a] = (down[a] % e[a] + e[a]) % e[a];
                            up[a] = (up[a] % e[a] + e[a]) % e[a];
                        } else {
                            if (outside(down, a)) out_faces[n_out++] = face_index(a, down[a] >= e[a]);
                            if (outside(up, a)) in_faces[n_in++] = face_index(a, up[a] >= e[a]);
                            leaves = leaves || outside(down, a);
                            enters = enters || outside(up, a);
                        }
                    }
                    if (leaves) {
                        r.outflow += f;
                        for (int k = 0; k < n_out; ++k) r.outflow_face[out_faces[k]] += f / n_out;
                    }
                    if (enters) {
                        g[i] = static_cast<double>(lattice.inflow()[i]);
                        r.inflow += g[i];
                        for (int k = 0; k < n_in; ++k) r.inflow_face[in_faces[k]] += g[i] / n_in;
                    } else {
                        g[i] = static_cast<double>(lattice(e.site(up[0], up[1], up[2]), i));
                    }
                }
                double before = 0.0, after = 0.0;
                for (double v : g) before += v;
                double rho = 1.0;
                if constexpr (!std::is_same_v<Density, UniformDensity>) rho = static_cast<double>(density[s]);
                collision.collide(g, rho);
                for (double v : g) after += v;
                r.absorbed += before - after;
            }
    return r;
}

}  // namespace lbl::analysis
