#pragma once
// What a collision policy is: a descriptor, the update matrix Lambda (for
// analysis) and the per-site update, written once for any value type V:
//   f <- f + density * Omega f,   Omega = Lambda - I   (the seed's scaling).
#include <array>
#include <concepts>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "lbl/core/eigen.hpp"
#include "lbl/descriptor/descriptor.hpp"
#include "lbl/descriptor/matrix.hpp"

namespace lbl {

template <class C>
concept Collision = Descriptor<typename C::descriptor> &&
    requires(const C& c, std::array<double, C::descriptor::q>& f, std::array<float, C::descriptor::q>& g) {
    { c.lambda() } -> std::convertible_to<Matrix<typename C::descriptor>>;
    c.collide(f, 1.0);
    c.collide(g, 1.0f);
};

/// Weight of direction i in a site's light density: C::fluence_weight where the collision's
/// populations are not radiance-like (the physical model's carry flux), 1 otherwise.
template <Collision C>
inline constexpr std::array<double, C::descriptor::q> fluence_weights = [] {
    if constexpr (requires { C::fluence_weight; }) return C::fluence_weight;
    else {
        std::array<double, C::descriptor::q> w{};
        w.fill(1.0);
        return w;
    }
}();

/// Isotropic radiance L enters direction i as 4 pi L sky_weights<C>[i]: C::sky_weight where the
/// collision defines one, the descriptor's weights otherwise.
template <Collision C>
inline constexpr std::array<double, C::descriptor::q> sky_weights = [] {
    if constexpr (requires { C::sky_weight; }) return C::sky_weight;
    else return C::descriptor::weight;
}();

/// Lambda of a site with medium density `density`: the collision's own lambda_at where it has
/// one (the physical model is exact in density), else the seed's scaling I + density (Lambda - I).
template <Collision C>
Matrix<typename C::descriptor> lambda_at_density(const C& c, double density) {
    using M = Matrix<typename C::descriptor>;
    if constexpr (requires { c.lambda_at(density); }) return c.lambda_at(density);
    else return M::Identity() + density * (c.lambda() - M::Identity());
}

}  // namespace lbl

namespace lbl {

/// Refuses a Lambda with an eigenvalue outside the unit circle: its uniform
/// mode would grow without bound. `parameters` names the offending settings.
template <int Q>
void require_bounded_spectrum(const Eigen::Matrix<double, Q, Q>& lambda, const std::string& parameters) {
    const Eigen::VectorXcd ev = lbl::eigenvalues(Eigen::MatrixXd(lambda));
    double radius = 0.0;
    for (const auto& e : ev) radius = std::max(radius, std::abs(e));
    if (radius <= 1.0 + 1e-9) return;
    std::ostringstream s;
    s << parameters << ": the update matrix has an eigenvalue of modulus " << radius
      << " > 1, so the model is unstable (reduce sigma_s or |g|)";
    throw std::invalid_argument(s.str());
}

}  // namespace lbl
