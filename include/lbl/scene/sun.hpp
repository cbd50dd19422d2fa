#pragma once
// Sunlight and skylight as inflow on the open faces of a lattice.
//
// The sun is collimated: irradiance E along a unit direction s (the way the
// light travels). A lattice carries light only along its velocities, so the
// beam is split over the d velocities c_k of the tightest cone that contains s:
//   sum_k f_k c_k = E s,   f_k >= 0,
// i.e. the inflow's flux vector is exact (the energy entering through every
// face is right at any sun angle) and so is its mean direction. The error is
// the split itself: the beams fan out by up to the angle between the chosen
// velocities (the `spread`, reported), which blurs shadows cast by the lattice,
// and a beam on a diagonal velocity (|c| = sqrt 2) carries a site density of
// E / sqrt 2, since it moves sqrt 2 sites per step. An inflow on velocity c_k
// enters through every face that c_k points into, so these are exactly the faces
// the sun shines through.
//
// The sky is isotropic radiance L: inflow f_i = 4 pi L w_i on every moving
// direction, the lattice's isotropic state of scalar density 4 pi L (w_i the
// seed's weights, or the collision's sky_weights: the physical model's
// populations carry flux, f_i = 4 pi L w_i / |c_i| with its ordinate weights).
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "lbl/core/validate.hpp"
#include "lbl/descriptor/descriptor.hpp"

namespace lbl::scene {

struct Sun {
    std::array<double, 3> direction{0.0, 0.0, -1.0};  ///< the way the light travels; need not be unit
    double intensity = 1.0;                           ///< irradiance on a plane facing the sun

    [[nodiscard]] std::array<double, 3> unit_direction() const {
        const double n = std::hypot(direction[0], direction[1], direction[2]);
        for (double c : direction)
            if (!std::isfinite(c)) throw std::invalid_argument("sun direction has a non-finite component");
        if (!(n > 0.0)) throw std::invalid_argument("sun direction is zero");
        return {direction[0] / n, direction[1] / n, direction[2] / n};
    }
    /// The unit direction for the ray tracers (renderer, Monte Carlo), divided by Eigen's norm: it
    /// may differ from unit_direction()'s hypot in the last bit.
    [[nodiscard]] Eigen::Vector3d unit_vector() const {
        (void)unit_direction();  // its checks
        Eigen::Vector3d d(direction[0], direction[1], direction[2]);
        // Eigen's norm squares the components: rescale those whose squares overflow or underflow.
        const double largest = d.cwiseAbs().maxCoeff();
        if (largest > 1e150 || largest < 1e-150) d /= largest;
        return d / d.norm();
    }
    void validate() const {
        (void)unit_direction();
        // As the sky's: the lattice's light is float, and a scattering medium gathers more than it.
        require_in_range("sun intensity", intensity, Range{0.0, 1e30});
    }
};

/// The sun's share of each direction's inflow (per unit irradiance) and the split's error.
template <Descriptor D>
struct SunSplit {
    std::array<double, D::q> inflow{};    ///< f_i per unit irradiance
    double spread_degrees = 0.0;          ///< largest angle between s and a velocity carrying light
    double mean_deviation_degrees = 0.0;  ///< flux-weighted mean of those angles
};

template <Descriptor D>
SunSplit<D> split_sun(const Sun& sun) {
    const auto s3 = sun.unit_direction();
    constexpr int d = D::d;
    for (int a = d; a < 3; ++a)
        if (s3[a] != 0.0)
            throw std::invalid_argument(std::string(D::name) + " has no velocity along axis " + std::to_string(a) +
                                        ", so the sun direction must have no component there");
    Eigen::Matrix<double, d, 1> s;
    for (int a = 0; a < d; ++a) s[a] = s3[a];
    s.normalize();

    auto velocity = [](int i) {
        Eigen::Matrix<double, d, 1> c;
        for (int a = 0; a < d; ++a) c[a] = D::c[i][a];
        return c;
    };
    auto angle = [&](int i) {
        const auto c = velocity(i);
        return std::acos(std::clamp(c.dot(s) / c.norm(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    };

    // Every set of d moving velocities whose cone holds s; keep the one whose
    // light deviates least from s on average (ties: the first in descriptor order).
    SunSplit<D> best;
    double best_cost = std::numeric_limits<double>::infinity();
    std::array<int, d> pick{};
    auto consider = [&]() {
        Eigen::Matrix<double, d, d> m;
        for (int k = 0; k < d; ++k) m.col(k) = velocity(pick[k]);
        if (std::abs(m.determinant()) < 1e-12) return;
        const Eigen::Matrix<double, d, 1> f = m.partialPivLu().solve(s);
        if (f.minCoeff() < -1e-12) return;
        double total = 0.0, deviation = 0.0, spread = 0.0;
        for (int k = 0; k < d; ++k) {
            const double fk = std::max(f[k], 0.0);
            if (fk == 0.0) continue;
            const double w = fk * velocity(pick[k]).norm();  // flux carried
            total += w;
            deviation += w * angle(pick[k]);
            spread = std::max(spread, angle(pick[k]));
        }
        const double cost = deviation / total;
        if (cost >= best_cost - 1e-12) return;
        best_cost = cost;
        best = {};
        for (int k = 0; k < d; ++k) best.inflow[pick[k]] = std::max(f[k], 0.0);
        best.spread_degrees = spread;
        best.mean_deviation_degrees = cost;
    };
    auto choose = [&](auto&& self, int k, int from) -> void {
        if (k == d) return consider();
        for (int i = from; i < D::q; ++i) {
            if (direction_class<D>[i] == DirectionClass::rest) continue;
            pick[k] = i;
            self(self, k + 1, i + 1);
        }
    };
    choose(choose, 0, 0);
    if (!std::isfinite(best_cost))
        throw std::logic_error(std::string(D::name) + ": no velocities span the sun direction");
    return best;
}

/// Inflow per direction for a sun and an isotropic sky of radiance `sky`; the sky enters
/// direction i as 4 pi sky sky_weight_i (a collision's sky_weights; the descriptor's weights by default).
template <Descriptor D>
std::array<double, D::q> sun_and_sky_inflow(const Sun& sun, double sky,
                                            const std::array<double, D::q>& sky_weight = D::weight) {
    sun.validate();
    require_in_range("sky radiance", sky, Range{0.0, std::numeric_limits<double>::max()});
    const SunSplit<D> split = split_sun<D>(sun);
    std::array<double, D::q> f{};
    for (int i = 0; i < D::q; ++i)
        f[i] = sun.intensity * split.inflow[i] +
               (direction_class<D>[i] == DirectionClass::rest ? 0.0 : 4.0 * std::numbers::pi * sky * sky_weight[i]);
    return f;
}

}  // namespace lbl::scene
