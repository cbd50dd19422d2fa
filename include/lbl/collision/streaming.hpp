#pragma once
// Pure streaming (a vacuum): Lambda = I, the site update leaves f unchanged.
// It is the stream-only ceiling of the benchmarks: the same access pattern as
// any collision, no arithmetic.
#include "lbl/collision/collision.hpp"

namespace lbl::collision {

template <Descriptor D>
class Streaming {
public:
    using descriptor = D;
    static constexpr int q = D::q;
    static constexpr bool isotropic = true;

    [[nodiscard]] Matrix<D> lambda() const { return Matrix<D>::Identity(); }

    template <class V>
    void collide(std::array<V, q>& /*f*/, const V& /*density*/) const {}
};

}  // namespace lbl::collision
