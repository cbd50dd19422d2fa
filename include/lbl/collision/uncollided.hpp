#pragma once
// The uncollided part of a seed-model lattice: each moving population keeps
// the share that did not interact, f_i <- (1 - density sigma_t) f_i, and
// nothing is scattered. Run with the sun's inflow alone, its steady state is
// the light that reached each site without a collision, the lattice's own
// first-scattering source; total minus uncollided is the light that has
// scattered at least once (exact by linearity: the Neumann series split into
// paths with and without a collision). For sigma_t > 1 the kept share is
// negative, as it is in the full model.
#include "lbl/collision/collision.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/value.hpp"

namespace lbl::collision {

template <Descriptor D>
class Uncollided {
public:
    using descriptor = D;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;
    static constexpr bool uses_rest = false;  // f_0 is never read or changed: the step leaves its slot out

    explicit Uncollided(ScatteringCoefficients s) : s_(s) { s_.validate(); }
    [[nodiscard]] const ScatteringCoefficients& coefficients() const { return s_; }

    [[nodiscard]] Matrix<D> lambda() const {
        Matrix<D> m = Matrix<D>::Identity();
        for (int i = 0; i < q; ++i)
            if (direction_class<D>[i] != DirectionClass::rest) m(i, i) = 1.0 - s_.sigma_t();
        return m;
    }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& f, const V& density) const {
        const V sigma_t = constant<V>(s_.sigma_t());
        for (int i = 0; i < q; ++i)
            if (direction_class<D>[i] != DirectionClass::rest) f[i] = f[i] - density * sigma_t * f[i];
    }

private:
    ScatteringCoefficients s_;
};

}  // namespace lbl::collision
