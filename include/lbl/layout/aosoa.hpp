#pragma once
// Array of structures of arrays: each row is cut into blocks of B consecutive
// sites; a block stores its q populations as q runs of B values. A SIMD batch
// of B sites is one aligned load, the CPU analogue of the seed's four sites per
// RGBA texel. A batch shifted by one site (the pull of an x-moving direction)
// spans two blocks and is assembled from two loads and a blend.
#include <type_traits>

#include "lbl/layout/layout.hpp"

namespace lbl::layout {

template <int B = 8>
struct AoSoA {
    static_assert(B >= 1 && B <= static_cast<int>(RowGeometry::max_lanes) && (B & (B - 1)) == 0,
                  "the block width is a power of two up to 16");
    static constexpr int block = B;
    static constexpr std::string_view name = "AoSoA";

    /// Population i of the site at `position` in a buffer of `positions` sites (see layout.hpp).
    template <int Q, class Int>
    static constexpr Int population(const Int& position, const std::type_identity_t<Int>& i,
                                    const std::type_identity_t<Int>& /*positions*/) {
        return (position / B * Q + i) * B + position % B;
    }
    /// Whole blocks: the last one's lanes past the last site are unused.
    template <int Q>
    static constexpr std::size_t flat_size(std::size_t sites) {
        return (sites + B - 1) / B * B * Q;
    }

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e) : rows_(e) {}

        // One block of slack at the end keeps the two-block load of the last block in bounds.
        [[nodiscard]] std::size_t size() const { return (rows_.padded_sites() + B) * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const { return at(rows_.position(site), i); }
        [[nodiscard]] std::size_t index(std::size_t row, long long x, int i) const {
            return at(rows_.position(row, x), i);
        }

        template <class V, class T>
        V load(const T* buffer, std::size_t row, long long x, int i) const {
            constexpr int W = lanes<V>;
            const std::size_t position = rows_.position(row, x);
            const T* p = buffer + at(position, i);
            if constexpr (W == 1) {
                return *p;
            } else if constexpr (W > B) {
                return load_lanes<V>(buffer, [&](int l) { return at(position + l, i); });
            } else {
                const int offset = static_cast<int>(position % B);
                if (offset == 0) return value_traits<V>::load_aligned(p);
                if (offset + W <= B) return value_traits<V>::load(p);
                // Lanes [0, k) lie at the end of this block's run, the rest at the start of the next block's.
                const int k = B - offset;
                const V head = value_traits<V>::load(p);
                const V tail = value_traits<V>::load(p + std::size_t(Q - 1) * B);
                return value_traits<V>::blend_first(k, head, tail);
            }
        }

        template <class V, class T>
        void store(T* buffer, std::size_t row, long long x, int i, const V& v) const {
            constexpr int W = lanes<V>;
            const std::size_t position = rows_.position(row, x);
            if constexpr (W == 1) {
                buffer[at(position, i)] = v;
            } else {
                if (W <= B && position % B + W <= B) value_traits<V>::store(buffer + at(position, i), v);
                else
                    store_lanes<V>(
                        buffer, [&](int l) { return at(position + l, i); }, v);
            }
        }

    private:
        [[nodiscard]] std::size_t at(std::size_t position, int i) const {
            return population<Q>(position, static_cast<std::size_t>(i), rows_.padded_sites());
        }
        RowGeometry rows_;
    };
};

static_assert(Layout<AoSoA<8>>);

}  // namespace lbl::layout
