#pragma once
// Array of structures: the q populations of a site are adjacent, as in the
// seed's textures (all directional densities of a site together). SIMD access
// to consecutive sites is a strided gather.
#include <type_traits>

#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct AoS {
    static constexpr std::string_view name = "AoS";

    /// Population i of the site at `position` in a buffer of `positions` sites (see layout.hpp).
    template <int Q, class Int>
    static constexpr Int population(const Int& position, const std::type_identity_t<Int>& i,
                                    const std::type_identity_t<Int>& /*positions*/) {
        return position * Q + i;
    }
    template <int Q>
    static constexpr std::size_t flat_size(std::size_t sites) {
        return sites * Q;
    }

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e) : rows_(e) {}
        [[nodiscard]] std::size_t size() const { return rows_.padded_sites() * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            return population<Q>(rows_.position(site), static_cast<std::size_t>(i), rows_.padded_sites());
        }
        [[nodiscard]] std::size_t index(std::size_t row, long long x, int i) const {
            return population<Q>(rows_.position(row, x), static_cast<std::size_t>(i), rows_.padded_sites());
        }
        template <class V, class T>
        V load(const T* buffer, std::size_t row, long long x, int i) const {
            return load_lanes<V>(buffer + index(row, x, i), [](int l) { return std::size_t(l) * Q; });
        }
        template <class V, class T>
        void store(T* buffer, std::size_t row, long long x, int i, const V& v) const {
            store_lanes<V>(
                buffer + index(row, x, i), [](int l) { return std::size_t(l) * Q; }, v);
        }

    private:
        RowGeometry rows_;
    };
};

static_assert(Layout<AoS>);

}  // namespace lbl::layout
