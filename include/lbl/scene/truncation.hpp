#pragma once
// Delta-M truncation of a forward-peaked phase function for the physical
// model's lattice (Wiscombe, J. Atmos. Sci. 34, 1977; docs/theory.md, "Forward
// peaks on a lattice"). The lattice's directions carry a radiance of angular
// order L: D3Q19's weights integrate polynomials to degree 5 and D3Q27's to
// degree 7, so the products of Legendre terms that the collision sums,
// P_l(n_i.n_j) L(n_j), are exact for l <= 2 and l <= 3. The phase function's
// moments chi_l beyond L are lost anyway; delta-M keeps chi_0 .. chi_L exactly
// by writing p = f delta(forward) + (1 - f) p*, with f = chi_(L+1), and
// lighting the lattice with the smoother p* (mean cosine
// g* = (chi_1 - f) / (1 - f), carried by HG as the lattice carries any g) and
// sigma_s* = (1 - f) sigma_s: the forward peak stays in the unscattered beam,
// whose extinction falls to sigma_t* = sigma_t - f sigma_s. The renderer adds
// the single scattering of sun with the untruncated phase function
// (Nakajima and Tanaka, JQSRT 40, 1988), along the same scaled extinction.
#include <algorithm>

#include "lbl/scene/medium.hpp"
#include "lbl/scene/scene.hpp"

namespace lbl::scene {

/// The highest Legendre order a lattice's directions represent exactly.
inline constexpr int represented_order(LatticeKind l) { return l == LatticeKind::d3q19 ? 2 : 3; }

/// The medium the lattice runs, and the share f of the scattering moved into the beam.
struct LatticeMedium {
    Medium medium;
    double fraction = 0.0;
};

/// The lattice's medium for `m` on `lattice`: for the physical model with delta-M, HG of g*
/// scattering sigma_s*; without truncation, HG of the phase function's mean cosine; the seed's
/// model as it is. A backward phase (chi_(L+1) <= 0) has no forward peak to move: f = 0.
inline LatticeMedium lattice_medium(const Medium& m, LatticeKind lattice, Truncation truncation) {
    if (m.model == Model::seed || m.isotropic()) return {m, 0.0};
    const phase::PhaseFunction p = m.phase_function();
    const double f = truncation == Truncation::delta_m
                         ? std::max(0.0, p.legendre_moment(represented_order(lattice) + 1))
                         : 0.0;
    Medium out = m;
    out.phase = phase::PhaseKind::henyey_greenstein;
    out.sigma_s = (1.0 - f) * m.sigma_s;
    out.g = (p.mean_cosine() - f) / (1.0 - f);
    return {out, f};
}
inline LatticeMedium lattice_medium(const Scene& s) { return lattice_medium(s.medium, s.lattice, s.truncation); }

}  // namespace lbl::scene
