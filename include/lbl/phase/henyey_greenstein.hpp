#pragma once
// Henyey-Greenstein phase function, as on the seed's slides (unnormalised;
// the collision normalises it over the lattice directions):
//   p(mu) = (1 - g^2) / (1 - 2 g mu + g^2)^(3/2)
// evaluated without cancellation near g = +-1 (hg_stable).
#include <algorithm>
#include <cmath>

#include "lbl/core/validate.hpp"

namespace lbl::phase {

/// Cosine of the scattering angle drawn from Henyey-Greenstein by inversion, u uniform in [0, 1).
/// The textbook form (1 + g^2 - s^2) / (2 g) cancels badly for small g; this is
/// the same expression with the division carried out, exact at g = 0 (2u - 1).
inline double hg_sample_cosine(double g, double u) {
    const double xi = 2 * u - 1;
    const double t = 1 + g * xi;
    const double c = (xi + 0.5 * g * (3 + xi * xi + 2 * g * xi + g * g * (xi * xi - 1))) / (t * t);
    return std::clamp(c, -1.0, 1.0);
}

/// HG at parameter g near +-1: the denominator 1 - 2 g mu + g^2 written as a sum of two
/// non-negative terms, (1 - g)^2 + 2 g (1 - mu) for g >= 0 and (1 + g)^2 - 2 g (1 + mu) for g < 0,
/// which does not cancel; mu clamped to [-1, 1] (n_i.n_i rounds to 1 + 2^-52).
inline double hg_stable(double g, double mu) {
    const double m = std::clamp(mu, -1.0, 1.0);
    const double denom = g >= 0.0 ? (1.0 - g) * (1.0 - g) + 2.0 * g * (1.0 - m)
                                  : (1.0 + g) * (1.0 + g) - 2.0 * g * (1.0 + m);
    return (1.0 - g) * (1.0 + g) / (denom * std::sqrt(denom));
}

class HenyeyGreenstein {
public:
    static constexpr bool isotropic = false;

    explicit HenyeyGreenstein(double g) : g_(g) {
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    }

    [[nodiscard]] double operator()(double cos_theta) const {
        return hg_stable(g_, cos_theta);
    }
    [[nodiscard]] double g() const { return g_; }
    [[nodiscard]] double mean_cosine() const { return g_; }
    template <class Uniform>
    [[nodiscard]] double sample_cosine(Uniform&& uniform) const {
        return hg_sample_cosine(g_, uniform());
    }

private:
    double g_;
};

}  // namespace lbl::phase
