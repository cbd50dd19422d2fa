#pragma once
// Henyey-Greenstein phase function, as on the seed's slides (unnormalised;
// the collision normalises it over the lattice directions):
//   p(mu) = (1 - g^2) / (1 - 2 g mu + g^2)^(3/2)
#include <cmath>

#include "lbl/core/validate.hpp"

namespace lbl::phase {

class HenyeyGreenstein {
public:
    static constexpr bool isotropic = false;

    explicit HenyeyGreenstein(double g) : g_(g) {
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    }

    [[nodiscard]] double operator()(double cos_theta) const {
        const double denom = 1.0 - 2.0 * g_ * cos_theta + g_ * g_;
        return (1.0 - g_ * g_) / (denom * std::sqrt(denom));
    }
    [[nodiscard]] double g() const { return g_; }

private:
    double g_;
};

}  // namespace lbl::phase
