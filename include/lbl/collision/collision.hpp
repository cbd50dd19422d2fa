#pragma once
// What a collision policy is: a descriptor, the update matrix Lambda (for
// analysis) and the per-site update, written once for any value type V:
//   f <- f + density * Omega f,   Omega = Lambda - I   (the seed's scaling).
#include <array>
#include <concepts>

#include <Eigen/Core>

#include "lbl/descriptor/descriptor.hpp"

namespace lbl {

template <Descriptor D>
using Matrix = Eigen::Matrix<double, D::q, D::q>;

template <class C>
concept Collision = Descriptor<typename C::descriptor> &&
    requires(const C& c, std::array<double, C::descriptor::q>& f, std::array<float, C::descriptor::q>& g) {
        { c.lambda() } -> std::convertible_to<Matrix<typename C::descriptor>>;
        c.collide(f, 1.0);
        c.collide(g, 1.0f);
    };

/// Lambda of a site with medium density `density`: I + density * (Lambda - I).
template <Collision C>
Matrix<typename C::descriptor> lambda_at_density(const C& c, double density) {
    using M = Matrix<typename C::descriptor>;
    return M::Identity() + density * (c.lambda() - M::Identity());
}

}  // namespace lbl
