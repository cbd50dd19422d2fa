#pragma once
// The seed's isotropic model, equations (6)-(7). Its Omega is a rank-one
// update plus a diagonal, so the site update costs O(q), not O(q^2):
//   (Omega f)_i = w_i (f_0 + sigma_s S) - sigma_t f_i,   S = sum_{j>0} f_j,
// and the rest direction takes what the moving ones gave up (seed_coefficients.hpp),
// which equals (Omega f)_0 = sigma_a S - f_0 in exact arithmetic. Without
// absorption (A = non_absorbing) f_0 is 0 throughout and its balance is left out.
#include "lbl/collision/absorption.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/value.hpp"
#include "lbl/phase/isotropic.hpp"

namespace lbl::collision {

template <Descriptor D, Absorption A = absorbing>
requires has_rest<D>
class SeedIsotropic {
public:
    using descriptor = D;
    using phase_type = phase::Isotropic;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;
    static constexpr bool uses_rest = A::absorbs;

    explicit SeedIsotropic(ScatteringCoefficients s) : s_(s) {
        s_.validate();
        require_absorption<A>(s_);
    }

    [[nodiscard]] const ScatteringCoefficients& coefficients() const { return s_; }
    [[nodiscard]] Matrix<D> lambda() const { return seed_lambda<D>(s_, phase::Isotropic{}); }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& f, const V& density) const {
        const auto moving = moving_sum(f);
        const V source = f[0] + constant<V>(s_.sigma_s) * moving.sum;
        const V sigma_t = constant<V>(s_.sigma_t());
        for (int i = 1; i < q; ++i) f[i] = f[i] + density * (share(i, source) - sigma_t * f[i]);
        if constexpr (uses_rest) f[0] = f[0] + (moving - moving_sum(f));
    }

private:
    /// w_i * source. Without the rest balance the bias of the float weights (12 fl(1/12) =
    /// 1 + 2^-25) would change the total by that much each step, so each weight is split into
    /// its float and the remainder: the share is then rounded once, without bias.
    template <class V>
    V share(int i, const V& source) const {
        if constexpr (uses_rest) {
            return constant<V>(D::weight[i]) * source;
        } else {
            const double hi = static_cast<float>(D::weight[i]);
            return lbl::fma(constant<V>(hi), source, constant<V>(D::weight[i] - hi) * source);
        }
    }

    ScatteringCoefficients s_;
};

}  // namespace lbl::collision
