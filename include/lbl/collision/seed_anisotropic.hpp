#pragma once
// The seed's anisotropic model: sigma_s in Omega_ij scaled by a phase function
// normalised per column with the isotropic weights (seed_coefficients.hpp).
// With the isotropic phase (or HG at g = 0) it is equations (6)-(7) again.
// The site update is a dense product over the moving directions; the rest
// direction takes what they gave up (seed_coefficients.hpp).
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/value.hpp"
#include "lbl/phase/henyey_greenstein.hpp"

namespace lbl::collision {

template <Descriptor D, class Phase = phase::HenyeyGreenstein>
    requires has_rest<D>
class SeedAnisotropic {
public:
    using descriptor = D;
    using phase_type = Phase;
    static constexpr int q = D::q;
    static constexpr bool isotropic = false;

    SeedAnisotropic(ScatteringCoefficients s, Phase phase) : s_(s), phase_(phase) {
        s_.validate();
        require_bounded_spectrum<q>(lambda(), "sigma_s = " + format_value(s.sigma_s) + ", sigma_a = " +
                                                  format_value(s.sigma_a) + ", g = " + format_value(phase.g()));
        const Matrix<D> omega = lambda() - Matrix<D>::Identity();
        for (int i = 0; i < q; ++i)
            for (int j = 0; j < q; ++j) omega_[i][j] = omega(i, j);
    }

    [[nodiscard]] const ScatteringCoefficients& coefficients() const { return s_; }
    [[nodiscard]] const Phase& phase() const { return phase_; }
    [[nodiscard]] Matrix<D> lambda() const { return seed_lambda<D>(s_, phase_); }
    [[nodiscard]] double omega(int i, int j) const { return omega_[i][j]; }

    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        const V moving = moving_sum(f);
        std::array<V, q> out;
        for (int i = 1; i < q; ++i) {
            V s = constant<V>(omega_[i][0]) * f[0];
            for (int j = 1; j < q; ++j) s = lbl::fma(constant<V>(omega_[i][j]), f[j], s);
            out[i] = f[i] + density * s;
        }
        out[0] = f[0] + (moving - moving_sum(out));
        f = out;
    }

private:
    ScatteringCoefficients s_;
    Phase phase_;
    std::array<std::array<double, q>, q> omega_{};
};

}  // namespace lbl::collision
