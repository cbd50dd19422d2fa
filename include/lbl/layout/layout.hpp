#pragma once
// A layout maps (site, direction) to a position in a population buffer.
// Sites are numbered x fastest: site = (z * ny + y) * nx + x. A layout type
// holds a mapping<q> built from the lattice extents, which gives the buffer
// size, the index of one population, and vector loads and stores of the
// populations of lanes<V> consecutive sites of one row.
#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>

#include "lbl/core/extents.hpp"
#include "lbl/core/value.hpp"

namespace lbl {

template <class L>
concept Layout = requires(const typename L::template mapping<19>& m, std::size_t site, int i, float* p) {
    { L::name } -> std::convertible_to<std::string_view>;
    typename L::template mapping<19>;
    { m.size() } -> std::same_as<std::size_t>;
    { m(site, i) } -> std::same_as<std::size_t>;
    { m.template load<float>(p, site, i) } -> std::same_as<float>;
    m.template store<float>(p, site, i, 1.0f);
};

namespace detail {

// Lane-by-lane access through any index function: the fallback of every layout.
template <class V, class T, class Index>
V load_lanes(const T* buffer, Index index) {
    if constexpr (lanes<V> == 1) {
        return buffer[index(0)];
    } else {
        alignas(64) std::array<T, lanes<V>> tmp;
        for (int l = 0; l < lanes<V>; ++l) tmp[l] = buffer[index(l)];
        return value_traits<V>::load_aligned(tmp.data());
    }
}

template <class V, class T, class Index>
void store_lanes(T* buffer, Index index, const V& v) {
    if constexpr (lanes<V> == 1) {
        buffer[index(0)] = v;
    } else {
        alignas(64) std::array<T, lanes<V>> tmp;
        v.store_aligned(tmp.data());
        for (int l = 0; l < lanes<V>; ++l) buffer[index(l)] = tmp[l];
    }
}

}  // namespace detail
}  // namespace lbl
