#pragma once
// Array of structures of arrays: each row is cut into blocks of B consecutive
// sites; a block stores its q populations as q runs of B values. A SIMD batch
// of B sites is one aligned load, the CPU analogue of the seed's four sites per
// RGBA texel. Rows are padded to a whole number of blocks; a batch shifted by
// one site (the pull of an x-moving direction) spans two blocks and is
// assembled from two loads and a blend.
#include "lbl/layout/layout.hpp"

namespace lbl::layout {

template <int B = 8>
struct AoSoA {
    static_assert(B >= 1 && (B & (B - 1)) == 0, "the block width is a power of two");
    static constexpr int block = B;
    static constexpr std::string_view name = "AoSoA";

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e)
            : nx_(static_cast<std::size_t>(e.nx)),
              blocks_per_row_((nx_ + B - 1) / B),
              rows_(static_cast<std::size_t>(e.ny * e.nz)) {}

        // One block of slack at the end keeps the loads of a shifted batch in bounds.
        [[nodiscard]] std::size_t size() const { return (rows_ * blocks_per_row_ + 1) * Q * B; }

        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            const std::size_t x = site % nx_, row = site / nx_;
            return ((row * blocks_per_row_ + x / B) * Q + static_cast<std::size_t>(i)) * B + x % B;
        }

        template <class V, class T>
        V load(const T* buffer, std::size_t site, int i) const {
            constexpr int W = lanes<V>;
            const T* p = buffer + (*this)(site, i);
            if constexpr (W == 1) {
                return *p;
            } else if constexpr (W > B) {
                return detail::load_lanes<V>(buffer, [&](int l) { return (*this)(site + l, i); });
            } else {
                const int offset = static_cast<int>(site % nx_ % B);
                if (offset == 0) return value_traits<V>::load_aligned(p);
                if (offset + W <= B) return value_traits<V>::load(p);
                // Lanes [0, k) lie at the end of this block, the rest at the start of the next.
                const int k = B - offset;
                const V head = value_traits<V>::load(p);
                const V tail = value_traits<V>::load(p + std::size_t(Q - 1) * B);  // lane k: next block's run
                return value_traits<V>::blend_first(k, head, tail);
            }
        }

        template <class V, class T>
        void store(T* buffer, std::size_t site, int i, const V& v) const {
            constexpr int W = lanes<V>;
            if constexpr (W == 1) {
                buffer[(*this)(site, i)] = v;
            } else {
                if (W <= B && site % nx_ % B + W <= B) value_traits<V>::store(buffer + (*this)(site, i), v);
                else detail::store_lanes<V>(buffer, [&](int l) { return (*this)(site + l, i); }, v);
            }
        }

    private:
        std::size_t nx_, blocks_per_row_, rows_;
    };
};

static_assert(Layout<AoSoA<8>>);

}  // namespace lbl::layout
