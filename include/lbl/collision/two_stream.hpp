#pragma once
// Two-stream model, equation (1) of the seed: a fraction rho of each stream
// continues, 1 - rho reverses. For velocity sets of one opposite pair
// (D1Q2 and its kin); with more pairs the streams would never mix.
#include "lbl/collision/collision.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/core/value.hpp"

namespace lbl::collision {

template <Descriptor D>
requires(D::q == 2 && !has_rest<D>) class TwoStream {
public:
    using descriptor = D;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;

    explicit TwoStream(double rho) : rho_(rho) {
        require_in_range("rho", rho, Range{0.0, 1.0, Bound::open, Bound::open});
    }

    [[nodiscard]] double rho() const { return rho_; }

    [[nodiscard]] Matrix<D> lambda() const {
        Matrix<D> m = Matrix<D>::Zero();
        for (int i = 0; i < q; ++i) {
            m(i, i) = rho_;
            m(i, D::opposite[i]) = 1.0 - rho_;
        }
        return m;
    }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& f, const V& density) const {
        const V reverse = density * constant<V>(1.0 - rho_);
        std::array<V, q> out;
        for (int i = 0; i < q; ++i) out[i] = f[i] + reverse * (f[D::opposite[i]] - f[i]);
        f = out;
    }

private:
    double rho_;
};

}  // namespace lbl::collision
