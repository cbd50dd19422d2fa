#pragma once
// The seed's isotropic model, equations (6)-(7). Its Omega is a rank-one
// update plus a diagonal, so the site update costs O(q), not O(q^2):
//   (Omega f)_i = w_i (f_0 + sigma_s S) - sigma_t f_i,   S = sum_{j>0} f_j,
// and the rest direction takes what the moving ones gave up (seed_coefficients.hpp),
// which equals (Omega f)_0 = sigma_a S - f_0 in exact arithmetic.
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/value.hpp"
#include "lbl/phase/isotropic.hpp"

namespace lbl::collision {

template <Descriptor D>
    requires has_rest<D>
class SeedIsotropic {
public:
    using descriptor = D;
    using phase_type = phase::Isotropic;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;

    explicit SeedIsotropic(ScatteringCoefficients s) : s_(s) { s_.validate(); }

    [[nodiscard]] const ScatteringCoefficients& coefficients() const { return s_; }
    [[nodiscard]] Matrix<D> lambda() const { return seed_lambda<D>(s_, phase::Isotropic{}); }

    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        const auto moving = moving_sum(f);
        const V source = f[0] + constant<V>(s_.sigma_s) * moving.sum;
        const V sigma_t = constant<V>(s_.sigma_t());
        for (int i = 1; i < q; ++i)
            f[i] = f[i] + density * (constant<V>(D::weight[i]) * source - sigma_t * f[i]);
        f[0] = f[0] + (moving - moving_sum(f));
    }

private:
    ScatteringCoefficients s_;
};

}  // namespace lbl::collision
