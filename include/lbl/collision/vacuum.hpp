#pragma once
// A vacuum: no scattering, no absorption. Lambda = I, the site update leaves f
// unchanged, and a step is pure streaming.
// It is the stream-only ceiling of the benchmarks: the same access pattern as
// any collision, no arithmetic.
#include "lbl/collision/collision.hpp"
#include "lbl/core/value.hpp"

namespace lbl::collision {

template <Descriptor D>
class Vacuum {
public:
    using descriptor = D;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;

    [[nodiscard]] Matrix<D> lambda() const { return Matrix<D>::Identity(); }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& /*f*/, const V& /*density*/) const {}
};

}  // namespace lbl::collision
