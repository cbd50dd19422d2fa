#pragma once
// The fused stream-collide step in gather (pull) form on the CPU:
//   f_i(r, t+1) = [ (I + density(r) Omega) g(r) ]_i,   g_j(r) = f_j(r - c_j, t),
// with g_j taken from the opposite face on a periodic axis, and the lattice's
// inflow on an open one.
//
// One kernel serves every value type V: a row is walked in groups of
// lanes<V> consecutive sites (one site for a scalar, a SIMD batch otherwise).
// Groups whose sources all lie inside the lattice load whole vectors through
// the layout; groups at a face, and the last partial group of a row, fetch
// lane by lane with the boundary rules. Every site is computed from the other
// buffer only, so rows run in parallel and the result depends neither on the
// thread count nor on the layout.
#include <algorithm>
#include <array>
#include <type_traits>

#include "lbl/backend/cpu/simd.hpp"
#include "lbl/collision/collision.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/core/lattice.hpp"

namespace lbl {

/// A homogeneous medium: density 1 at every site (no density buffer read).
struct UniformDensity {};

namespace detail {

template <Descriptor D>
constexpr int velocity(int i, int axis) {
    return axis < D::d ? D::c[i][axis] : 0;
}

constexpr long long wrap(long long s, long long n) { return ((s % n) + n) % n; }

}  // namespace detail

namespace cpu {

/// Medium density of `valid` consecutive sites from site0 as a V (lanes past `valid` are 0).
template <class V, class Density>
V density_of(const Density& density, std::size_t site0, int valid) {
    using T = typename value_traits<V>::scalar_type;
    if constexpr (std::is_same_v<Density, UniformDensity>) {
        return constant<V>(1.0);
    } else {
        if constexpr (std::is_same_v<typename Density::value_type, T>)
            if (valid == lanes<V>) return value_traits<V>::load(density.data() + site0);
        alignas(64) std::array<T, lanes<V>> lane{};
        for (int l = 0; l < valid; ++l) lane[l] = static_cast<T>(density[site0 + l]);
        return value_traits<V>::load_aligned(lane.data());
    }
}

/// Below this many sites a step runs on one thread: forking costs more than it saves.
inline constexpr std::size_t parallel_threshold = 4096;

template <class Exec = simd, Descriptor D, Layout L, std::floating_point T, Collision C,
          class Density = UniformDensity>
    requires std::is_same_v<typename C::descriptor, D>
void stream_collide(Lattice<D, L, T>& lattice, const C& collision, const Density& density = {}) {
    using V = typename Exec::template value<T>;
    using traits = value_traits<V>;
    constexpr int q = D::q;
    constexpr int W = lanes<V>;

    const Extents e = lattice.extents();
    if constexpr (!std::is_same_v<Density, UniformDensity>) {
        const Extents de = density.extents();
        if (de.nx != e.nx || de.ny != e.ny || de.nz != e.nz)
            throw std::invalid_argument("density field size does not match the lattice size");
    }
    const Boundaries b = lattice.boundaries();
    const auto& map = lattice.mapping();
    const T* cur = lattice.populations().data();
    T* next = lattice.next_populations().data();
    const std::array<T, q> inflow = lattice.inflow();
    const long long rows = e.ny * e.nz;
    const std::size_t sites = e.sites();

    // Source of direction i for the site at x in a row whose source row starts at `row_start`
    // (-1: outside): the population index, or -1 for inflow.
    auto source_index = [&](long long row_start, long long x, int i) -> long long {
        if (row_start < 0) return -1;
        long long sx = x - detail::velocity<D>(i, 0);
        if (sx < 0 || sx >= e.nx) {
            if (!b.is_periodic(0)) return -1;
            sx = detail::wrap(sx, e.nx);
        }
        return static_cast<long long>(map(static_cast<std::size_t>(row_start + sx), i));
    };

#pragma omp parallel for schedule(static) if (sites >= parallel_threshold)
    for (long long row = 0; row < rows; ++row) {
        const long long y = row % e.ny;
        const long long z = row / e.ny;
        // Site index of (0, y - c_y, z - c_z) per direction, or -1 when that row lies outside.
        std::array<long long, q> source_row;
        for (int i = 0; i < q; ++i) {
            long long sy = y - detail::velocity<D>(i, 1);
            long long sz = z - detail::velocity<D>(i, 2);
            bool outside = false;
            if (sy < 0 || sy >= e.ny) {
                if (b.is_periodic(1)) sy = detail::wrap(sy, e.ny); else outside = true;
            }
            if (sz < 0 || sz >= e.nz) {
                if (b.is_periodic(2)) sz = detail::wrap(sz, e.nz); else outside = true;
            }
            source_row[i] = outside ? -1 : static_cast<long long>(e.site(0, sy, sz));
        }
        const std::size_t row_site = e.site(0, y, z);

        for (long long x0 = 0; x0 < e.nx; x0 += W) {
            const int valid = static_cast<int>(std::min<long long>(W, e.nx - x0));
            const std::size_t site0 = row_site + static_cast<std::size_t>(x0);
            std::array<V, q> f;
            for (int i = 0; i < q; ++i) {
                const long long sx0 = x0 - detail::velocity<D>(i, 0);
                if (valid == W && source_row[i] >= 0 && sx0 >= 0 && sx0 + W <= e.nx) {
                    f[i] = map.template load<V>(cur, static_cast<std::size_t>(source_row[i] + sx0), i);
                } else {
                    alignas(64) std::array<T, W> lane{};
                    for (int l = 0; l < valid; ++l) {
                        const long long s = source_index(source_row[i], x0 + l, i);
                        lane[l] = s < 0 ? inflow[i] : cur[s];
                    }
                    f[i] = traits::load_aligned(lane.data());
                }
            }
            const V d = density_of<V>(density, site0, valid);

            collision.collide(f, d);

            for (int i = 0; i < q; ++i) {
                if (valid == W) {
                    map.template store<V>(next, site0, i, f[i]);
                } else {
                    alignas(64) std::array<T, W> lane;
                    if constexpr (W == 1) lane[0] = f[i]; else f[i].store_aligned(lane.data());
                    for (int l = 0; l < valid; ++l) next[map(site0 + l, i)] = lane[l];
                }
            }
        }
    }
    lattice.swap_buffers();
}

}  // namespace cpu
}  // namespace lbl
