#pragma once
// Structure of arrays: one contiguous array per direction (direction-major),
// so the populations of consecutive sites are adjacent: SIMD access is one
// load or store. Consecutive direction arrays are skewed by two cache lines so
// that the 2q streams of a step do not fall into the same cache sets.
#include <type_traits>

#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct SoA {
    static constexpr std::string_view name = "SoA";
    static constexpr std::size_t skew = 32;  ///< sites between direction arrays beyond the lattice

    /// Population i of the site at `position` in a buffer of `positions` sites (see layout.hpp).
    template <int Q, class Int>
    static constexpr Int population(const Int& position, const std::type_identity_t<Int>& i,
                                    const std::type_identity_t<Int>& positions) {
        return i * positions + position;
    }
    template <int Q>
    static constexpr std::size_t flat_size(std::size_t sites) {
        return sites * Q;
    }

    template <int Q>
    class mapping {
    public:
        /// A direction's sites of a row lie one after the other: index(row, x, i) + k is x + k's.
        static constexpr bool consecutive_x = true;

        explicit mapping(const Extents& e) : rows_(e), stride_(rows_.padded_sites() + skew) {}
        [[nodiscard]] std::size_t size() const { return stride_ * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            return population<Q>(rows_.position(site), static_cast<std::size_t>(i), stride_);
        }
        [[nodiscard]] std::size_t index(std::size_t row, long long x, int i) const {
            return population<Q>(rows_.position(row, x), static_cast<std::size_t>(i), stride_);
        }
        template <class V, class T>
        V load(const T* buffer, std::size_t row, long long x, int i) const {
            return value_traits<V>::load(buffer + index(row, x, i));
        }
        template <class V, class T>
        void store(T* buffer, std::size_t row, long long x, int i, const V& v) const {
            value_traits<V>::store(buffer + index(row, x, i), v);
        }

    private:
        RowGeometry rows_;
        std::size_t stride_;
    };
};

static_assert(Layout<SoA>);

}  // namespace lbl::layout
