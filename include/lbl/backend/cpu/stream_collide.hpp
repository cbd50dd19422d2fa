#pragma once
// The fused stream-collide step in gather (pull) form on the CPU:
//   f_i(r, t+1) = [ (I + density(r) Omega) g(r) ]_i,   g_j(r) = f_j(r - c_j, t),
// with g_j taken from the opposite face on a periodic axis, and the lattice's
// inflow on an open one.
//
// One kernel serves every value type V: a row is walked in groups of
// lanes<V> consecutive sites (one site for a scalar, a SIMD batch otherwise).
// Pulls across the x faces read the row halo, filled before the step; pulls
// across the y and z faces pick the wrapped row or the inflow per row. So
// every group is plain vector loads, one collision, plain vector stores. Every
// site is computed from the other buffer only, so rows run in parallel and the
// result depends neither on the thread count nor on the layout.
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

/// Writes the x halo of every row of the current buffer: the sites x = -1 and x = nx that the
/// x-moving directions pull from hold the periodic image or the inflow.
template <Descriptor D, Layout L, std::floating_point T>
void fill_x_halo(Lattice<D, L, T>& lattice) {
    const Extents e = lattice.extents();
    const auto& map = lattice.mapping();
    T* cur = lattice.populations().data();
    const bool periodic = lattice.boundaries().is_periodic(0);
    const auto inflow = lattice.inflow();
    const long long rows = e.ny * e.nz;
#pragma omp parallel for schedule(static) if (e.sites() >= parallel_threshold)
    for (long long r = 0; r < rows; ++r) {
        const auto row = static_cast<std::size_t>(r);
        for (int i = 0; i < D::q; ++i) {
            const int cx = detail::velocity<D>(i, 0);
            if (cx == 0) continue;
            const long long halo = cx > 0 ? -1 : e.nx;       // where the pull of x = 0 or x = nx - 1 reads
            const long long image = cx > 0 ? e.nx - 1 : 0;   // its periodic image
            cur[map.index(row, halo, i)] = periodic ? cur[map.index(row, image, i)] : inflow[i];
        }
    }
}

template <class Exec = simd, Descriptor D, Layout L, std::floating_point T, Collision C,
          class Density = UniformDensity>
    requires std::is_same_v<typename C::descriptor, D>
void stream_collide(Lattice<D, L, T>& lattice, const C& collision, const Density& density = {}) {
    using V = typename Exec::template value<T>;
    constexpr int q = D::q;
    constexpr int W = lanes<V>;
    static_assert(W <= static_cast<int>(RowGeometry::max_lanes), "SIMD groups wider than the row padding");

    const Extents e = lattice.extents();
    if constexpr (!std::is_same_v<Density, UniformDensity>) {
        const Extents de = density.extents();
        if (de.nx != e.nx || de.ny != e.ny || de.nz != e.nz)
            throw std::invalid_argument("density field size does not match the lattice size");
    }
    fill_x_halo(lattice);
    const Boundaries b = lattice.boundaries();
    const auto& map = lattice.mapping();
    const T* cur = lattice.populations().data();
    T* next = lattice.next_populations().data();
    std::array<V, q> inflow;
    for (int i = 0; i < q; ++i) inflow[i] = V(lattice.inflow()[i]);
    const long long rows = e.ny * e.nz;

#pragma omp parallel for schedule(static) if (e.sites() >= parallel_threshold)
    for (long long r = 0; r < rows; ++r) {
        const long long y = r % e.ny;
        const long long z = r / e.ny;
        // Source row of each direction, or -1 when it lies outside an open face.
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
            source_row[i] = outside ? -1 : sz * e.ny + sy;
        }
        const auto row = static_cast<std::size_t>(r);
        const std::size_t row_site = static_cast<std::size_t>(r * e.nx);

        // Whole groups throughout: the last, partial one reads and writes the row padding.
        for (long long x0 = 0; x0 < e.nx; x0 += W) {
            std::array<V, q> f;
            for (int i = 0; i < q; ++i)
                f[i] = source_row[i] < 0 ? inflow[i]
                                         : map.template load<V>(cur, static_cast<std::size_t>(source_row[i]),
                                                                x0 - detail::velocity<D>(i, 0), i);
            const int valid = static_cast<int>(std::min<long long>(W, e.nx - x0));
            collision.collide(f, density_of<V>(density, row_site + static_cast<std::size_t>(x0), valid));
            for (int i = 0; i < q; ++i) map.template store<V>(next, row, x0, i, f[i]);
        }
    }
    lattice.swap_buffers();
}

}  // namespace cpu
}  // namespace lbl
