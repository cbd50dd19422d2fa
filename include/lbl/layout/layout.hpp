#pragma once
// A layout maps (site, direction) to a position in a population buffer.
//
// Every layout stores the lattice as rows along x (row = z * ny + y) with the
// same padded row geometry: a halo in front of x = 0 and room after x = nx - 1,
// so that the pull of an x-moving direction and the last, partial SIMD group
// of a row read and write plain vectors. The backend fills the halo sites
// x = -1 and x = nx with the periodic image or the inflow before each step.
//
// A layout type holds a mapping<q> built from the lattice extents, giving the
// buffer size, the index of one population, and loads and stores of the
// populations of lanes<V> consecutive sites of a row.
//
// Its index formula is written once, as the template
// population<q>(position, i, positions) over an integer type: population i of
// the site at `position` in a buffer that holds `positions` sites per
// direction. The mapping calls it with the padded row position; the GPU
// buffers, unpadded, call it with the site number (flat_size<q>(sites) entries),
// and the GLSL index is the same template instantiated with codegen::Int.
#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>

#include "lbl/core/extents.hpp"
#include "lbl/core/value.hpp"

namespace lbl {

/// The padded row geometry shared by all layouts. x runs from -halo to pitch - halo - 1.
struct RowGeometry {
    static constexpr std::size_t halo = 16;       ///< sites before x = 0 (64 bytes of float: aligned rows)
    static constexpr std::size_t max_lanes = 16;  ///< widest SIMD group the padding allows

    std::size_t nx = 1, rows = 1, pitch = 1;

    explicit RowGeometry(const Extents& e)
        : nx(static_cast<std::size_t>(e.nx)),
          rows(static_cast<std::size_t>(e.ny * e.nz)),
          pitch(round_up(halo + nx + 1 + max_lanes, max_lanes)) {}

    static constexpr std::size_t round_up(std::size_t n, std::size_t m) { return (n + m - 1) / m * m; }

    /// Position of (row, x) counted in sites from the start of the buffer's first row.
    [[nodiscard]] std::size_t position(std::size_t row, long long x) const {
        return row * pitch + static_cast<std::size_t>(static_cast<long long>(halo) + x);
    }
    [[nodiscard]] std::size_t position(std::size_t site) const {
        return position(site / nx, static_cast<long long>(site % nx));
    }
    [[nodiscard]] std::size_t padded_sites() const { return rows * pitch; }
};

template <class L>
concept Layout = requires(const typename L::template mapping<19>& m, std::size_t site, long long x, int i, float* p) {
    { L::name } -> std::convertible_to<std::string_view>;
    typename L::template mapping<19>;
    { L::template population<19>(site, site, site) } -> std::same_as<std::size_t>;
    { L::template flat_size<19>(site) } -> std::same_as<std::size_t>;
    { m.size() } -> std::same_as<std::size_t>;
    { m(site, i) } -> std::same_as<std::size_t>;
    { m.index(site, x, i) } -> std::same_as<std::size_t>;
    { m.template load<float>(p, site, x, i) } -> std::same_as<float>;
    m.template store<float>(p, site, x, i, 1.0f);
};

namespace detail {

// Lane-by-lane access through an index function: the fallback of every layout.

}  // namespace detail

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
}  // namespace lbl
