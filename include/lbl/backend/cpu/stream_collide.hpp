#pragma once
// The fused stream-collide step in gather (pull) form on the CPU:
//   f_i(r, t+1) = [ (I + density(r) Omega) g(r) ]_i,   g_j(r) = f_j(r - c_j, t),
// with g_j taken from the opposite face on a periodic axis, and the lattice's
// inflow on an open one. Each site is written once from values of the other
// buffer, so rows run in parallel and results do not depend on thread count.
#include <array>
#include <type_traits>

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

template <class T, class Density>
T density_at(const Density& density, std::size_t site) {
    if constexpr (std::is_same_v<Density, UniformDensity>) return T(1);
    else return static_cast<T>(density[site]);
}

}  // namespace detail

namespace cpu {

/// Below this many sites a step runs on one thread: forking costs more than it saves.
inline constexpr std::size_t parallel_threshold = 4096;

template <Descriptor D, Layout L, std::floating_point T, Collision C, class Density = UniformDensity>
    requires std::is_same_v<typename C::descriptor, D>
void stream_collide(Lattice<D, L, T>& lattice, const C& collision, const Density& density = {}) {
    constexpr int q = D::q;
    const Extents e = lattice.extents();
    if constexpr (!std::is_same_v<Density, UniformDensity>) {
        const Extents de = density.extents();
        if (de.nx != e.nx || de.ny != e.ny || de.nz != e.nz)
            throw std::invalid_argument("density field size does not match the lattice size");
    }
    const Boundaries b = lattice.boundaries();
    const std::size_t sites = e.sites();
    const T* cur = lattice.populations().data();
    T* next = lattice.next_populations().data();
    const std::array<T, q> inflow = lattice.inflow();
    const long long rows = e.ny * e.nz;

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
        for (long long x = 0; x < e.nx; ++x) {
            std::array<T, q> f;
            for (int i = 0; i < q; ++i) {
                long long sx = x - detail::velocity<D>(i, 0);
                bool outside = source_row[i] < 0;
                if (sx < 0 || sx >= e.nx) {
                    if (b.is_periodic(0)) sx = detail::wrap(sx, e.nx); else outside = true;
                }
                f[i] = outside ? inflow[i]
                               : cur[L::template index<q>(static_cast<std::size_t>(source_row[i] + sx), i, sites)];
            }
            const std::size_t site = e.site(x, y, z);
            collision.collide(f, detail::density_at<T>(density, site));
            for (int i = 0; i < q; ++i) next[L::template index<q>(site, i, sites)] = f[i];
        }
    }
    lattice.swap_buffers();
}

}  // namespace cpu
}  // namespace lbl
