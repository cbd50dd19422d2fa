#pragma once
// The seed's anisotropic model: sigma_s in Omega_ij scaled by a phase function
// normalised per column with the isotropic weights (seed_coefficients.hpp).
// With the isotropic phase (or HG at g = 0) it is equations (6)-(7) again.
// The site update is a dense product over the moving directions; the rest
// direction takes what they gave up (seed_coefficients.hpp); without
// absorption (A = non_absorbing) it is 0 throughout and left out.
#include <type_traits>

#include "lbl/collision/absorption.hpp"
#include "lbl/collision/dense_update.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/value.hpp"
#include "lbl/phase/henyey_greenstein.hpp"

namespace lbl::collision {

template <Descriptor D, class Phase = phase::HenyeyGreenstein, Absorption A = absorbing>
requires has_rest<D>
class SeedAnisotropic {
public:
    using descriptor = D;
    using phase_type = Phase;
    static constexpr int q = D::q;
    static constexpr bool isotropic = false;
    static constexpr bool uses_rest = A::absorbs;

    SeedAnisotropic(ScatteringCoefficients s, Phase phase)
        : s_(s), phase_(phase), omega_(checked_omega(s_, phase)), product_(omega_) {}

    [[nodiscard]] const ScatteringCoefficients& coefficients() const { return s_; }
    [[nodiscard]] const Phase& phase() const { return phase_; }
    [[nodiscard]] Matrix<D> lambda() const { return seed_lambda<D>(s_, phase_); }
    [[nodiscard]] double omega(int i, int j) const { return omega_[i][j]; }
    /// Whether the product runs on the reflection blocks (collision/reflection_blocks.hpp).
    [[nodiscard]] bool blocked() const { return product_.blocked(); }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& f, const V& density) const {
        const auto moving = moving_sum(f);
        auto out = dense_update(product_, f, density);
        if constexpr (uses_rest) out[0] = f[0] + (moving - moving_sum(out));
        f = out;
    }

private:
    using Omega = std::array<std::array<double, q>, q>;

    static Omega checked_omega(ScatteringCoefficients& s, const Phase& phase) {
        s.validate();
        require_absorption<A>(s);
        const Matrix<D> lambda = seed_lambda<D>(s, phase);
        require_bounded_spectrum<q>(lambda, "sigma_s = " + format_value(s.sigma_s) + ", sigma_a = " +
                                                format_value(s.sigma_a) + ", g = " + format_value(phase.g()));
        const Matrix<D> omega = lambda - Matrix<D>::Identity();
        Omega out{};
        for (int i = 0; i < q; ++i)
            for (int j = 0; j < q; ++j) out[i][j] = omega(i, j);
        return out;
    }

    ScatteringCoefficients s_;
    Phase phase_;
    Omega omega_;
    ScatteringProduct<D, uses_rest> product_;
};

}  // namespace lbl::collision
