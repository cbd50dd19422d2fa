#pragma once
// A water cloud's phase function: Jendersie and d'Eon's fit of Mie scattering
// by water droplets (SIGGRAPH 2023 talk, "An Approximate Mie Scattering
// Function for Fog and Cloud Rendering"), a blend of Henyey-Greenstein and
// Draine (ApJ 598, 2003):
//   p(mu) = (1 - w) HG(mu; g_hg) + w D(mu; g_d, alpha),
//   D(mu; g, alpha) = HG(mu; g) (1 + alpha mu^2) / (1 + alpha (1 + 2 g^2) / 3),
// with the parameters fitted to the droplet diameter d in micrometres
// (5 <= d <= 50):
//   g_hg = exp(-0.0990567 / (d - 1.67154)),   g_d = exp(-2.20679 / (d + 3.91029) - 0.428934),
//   alpha = exp(3.62489 - 8.29288 / (d + 5.52825)),   w = exp(-0.599085 / (d - 0.641583) - 0.665888).
// At d = 20: g_hg 0.9946 (the diffraction peak), g_d 0.594, alpha 27.1, w 0.498.
// As HenyeyGreenstein here, p is normalised to mean 1 over the sphere
// (integral 4 pi); divide by 4 pi for a probability density.
#include <array>
#include <cmath>
#include <numbers>

#include "lbl/core/validate.hpp"
#include "lbl/phase/henyey_greenstein.hpp"

namespace lbl::phase {

/// Draine's phase function: HG times (1 + alpha mu^2), renormalised.
class Draine {
public:
    static constexpr bool isotropic = false;

    Draine(double g, double alpha) : hg_(g), alpha_(alpha) {
        require_in_range("Draine alpha", alpha, Range{0.0, infinity, Bound::closed, Bound::open});
    }
    [[nodiscard]] double operator()(double mu) const {
        const double g = hg_.g();
        return hg_(mu) * (1.0 + alpha_ * mu * mu) / (1.0 + alpha_ * (1.0 + 2.0 * g * g) / 3.0);
    }
    /// Mean cosine: <mu> under HG is g, <mu^3> is g (3 + 2 g^2) / 5 (HG's Legendre moments are g^l).
    [[nodiscard]] double mean_cosine() const {
        const double g = hg_.g();
        return g * (1.0 + alpha_ * (3.0 + 2.0 * g * g) / 5.0) / (1.0 + alpha_ * (1.0 + 2.0 * g * g) / 3.0);
    }
    /// A cosine drawn exactly: HG by inversion, kept with probability (1 + alpha mu^2) / (1 + alpha)
    /// (accepts more than half the draws for any g and alpha >= 0).
    template <class Uniform>
    [[nodiscard]] double sample_cosine(Uniform&& uniform) const {
        for (;;) {
            const double mu = hg_sample_cosine(hg_.g(), uniform());
            if (uniform() * (1.0 + alpha_) <= 1.0 + alpha_ * mu * mu) return mu;
        }
    }
    [[nodiscard]] double g() const { return hg_.g(); }
    [[nodiscard]] double alpha() const { return alpha_; }

private:
    HenyeyGreenstein hg_;
    double alpha_;
};

/// The fitted droplet-cloud phase function.
class CloudPhase {
public:
    static constexpr bool isotropic = false;
    static constexpr double min_diameter = 5.0, max_diameter = 50.0;  ///< the fit's range, micrometres

    explicit CloudPhase(double diameter = 20.0)
        : diameter_(checked(diameter)),
          hg_(std::exp(-0.0990567 / (diameter - 1.67154))),
          draine_(std::exp(-2.20679 / (diameter + 3.91029) - 0.428934),
                  std::exp(3.62489 - 8.29288 / (diameter + 5.52825))),
          w_(std::exp(-0.599085 / (diameter - 0.641583) - 0.665888)) {}

    [[nodiscard]] double operator()(double mu) const { return (1.0 - w_) * hg_(mu) + w_ * draine_(mu); }
    [[nodiscard]] double mean_cosine() const { return (1.0 - w_) * hg_.g() + w_ * draine_.mean_cosine(); }
    template <class Uniform>
    [[nodiscard]] double sample_cosine(Uniform&& uniform) const {
        if (uniform() < w_) return draine_.sample_cosine(uniform);
        return hg_sample_cosine(hg_.g(), uniform());
    }
    [[nodiscard]] double diameter() const { return diameter_; }
    [[nodiscard]] const HenyeyGreenstein& peak() const { return hg_; }
    [[nodiscard]] const Draine& draine() const { return draine_; }
    [[nodiscard]] double draine_weight() const { return w_; }

private:
    static double checked(double d) {
        require_in_range("droplet diameter (micrometres)", d, Range{min_diameter, max_diameter});
        return d;
    }
    double diameter_;
    HenyeyGreenstein hg_;
    Draine draine_;
    double w_;
};

}  // namespace lbl::phase
