#pragma once
// The fused stream-collide step in gather (pull) form on the CPU:
//   f_i(r, t+1) = [ (I + density(r) Omega) g(r) ]_i,   g_j(r) = f_j(r - c_j, t),
// with g_j taken from the opposite face on a periodic axis, and the lattice's
// inflow on an open one (the pull rule of layout/pull.hpp, which the GPU shares).
//
// One kernel serves every value type V: a row is walked in groups of
// lanes<V> consecutive sites (one site for a scalar, a SIMD batch otherwise).
// Pulls across the x faces read the row halo, filled before the step; pulls
// across the y and z faces pick the wrapped row or the inflow per row. So
// every group is plain vector loads, one collision, plain vector stores. Every
// site is computed from the other buffer only, so rows run in parallel and the
// result depends neither on the thread count nor on the layout.
//
// What a scene does not need is left out by the types it passes: a collision
// that leaves the rest direction out (leaves_rest_out, no absorption) has its
// rest slot neither loaded nor stored; a SparseDensity's empty blocks are
// streamed without a collision (the identity there, bit for bit); with
// UniformDensity no density is read.
#include <algorithm>
#include <array>
#include <cstdint>
#include <type_traits>

#include "lbl/backend/cpu/simd.hpp"
#include "lbl/collision/absorption.hpp"
#include "lbl/collision/collision.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/layout/block_mask.hpp"
#include "lbl/layout/pull.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/streaming/streaming.hpp"

namespace lbl {

namespace detail {

template <Descriptor D>
constexpr int velocity(int i, int axis) {
    return axis < D::d ? D::c[i][axis] : 0;
}

}  // namespace detail

namespace cpu {

/// Medium density of `valid` consecutive sites from site0 as a V (lanes past `valid` are 0).
template <class V, class Density>
LBL_INLINE V density_lanes(const Density& density, std::size_t site0, int valid) {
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

/// Whether a step's loops over rows fork: enough sites, and more than one row to share out
/// (a long D1Q2 line is one row; forking for it only makes the other threads wait).
inline bool parallel_rows(const Extents& e) { return e.sites() >= parallel_threshold && e.ny * e.nz > 1; }

/// Rows of the neighbours of row (y, z) along +-c_i (sign -1: the sources a pull reads, +1: the
/// destinations a push writes), wrapped on periodic faces, -1 outside an open one.
template <Descriptor D>
std::array<long long, D::q> neighbour_rows(const Extents& e, const Boundaries& b, long long y, long long z, int sign) {
    std::array<long long, D::q> rows;
    for (int i = 0; i < D::q; ++i) {  // a push to r + c is the pull rule's read of r - (-c)
        const auto along_y = pull_along<long long>(y, -sign * detail::velocity<D>(i, 1), e.ny, b.is_periodic(1));
        const auto along_z = pull_along<long long>(z, -sign * detail::velocity<D>(i, 2), e.nz, b.is_periodic(2));
        rows[i] = along_y.outside || along_z.outside ? -1 : along_z.position * e.ny + along_y.position;
    }
    return rows;
}

/// Writes the x halo of every row: the sites x = -1 and x = nx that the pulls of direction i
/// from x = 0 and x = nx - 1 read (in buffer slot i, or its opposite's where `swapped`) hold the
/// periodic image or the inflow.
template <class Lat>
void fill_x_halo(Lat& lattice, bool swapped) {
    using D = typename Lat::descriptor;
    const Extents e = lattice.extents();
    const auto& map = lattice.mapping();
    auto* cur = lattice.populations().data();
    const bool periodic = lattice.boundaries().is_periodic(0);
    const auto inflow = lattice.inflow();
    const long long rows = e.ny * e.nz;
#pragma omp parallel for schedule(static) if (parallel_rows(e))
    for (long long r = 0; r < rows; ++r) {
        const auto row = static_cast<std::size_t>(r);
        for (int i = 0; i < D::q; ++i) {
            const int cx = detail::velocity<D>(i, 0);
            if (cx == 0) continue;
            const int slot = swapped ? D::opposite[i] : i;
            // The edge site's pull of direction i reads the halo at edge - cx: fill it with what the
            // pull rule gives there.
            const long long edge = cx > 0 ? 0 : e.nx - 1;
            const auto from = pull_along<long long>(edge, cx, e.nx, periodic);
            cur[map.index(row, edge - cx, slot)] = from.outside ? inflow[i]
                                                                : cur[map.index(row, from.position, slot)];
        }
    }
}

/// The first direction a step loads and stores: 1 when the collision leaves the rest direction out.
template <class C>
inline constexpr int first_direction = leaves_rest_out<C> ? 1 : 0;

namespace detail {

/// `valid` consecutive floats from p as a V (lanes past `valid` are 0).
template <class V>
LBL_INLINE V lanes_from(const float* p, int valid) {
    using T = typename value_traits<V>::scalar_type;
    if constexpr (std::is_same_v<T, float>)
        if (valid == lanes<V>) return value_traits<V>::load(p);
    alignas(64) std::array<T, lanes<V>> lane{};
    for (int l = 0; l < valid; ++l) lane[l] = static_cast<T>(p[l]);
    return value_traits<V>::load_aligned(lane.data());
}

/// Collides the group of `valid` sites from x0 of a row, unless its block is empty: there the
/// collision is the identity and the group only streams (a source is 0 where the density is).
/// Then a SourcedDensity's source, if it has one (core/source.hpp).
template <class V, class C, class Density>
LBL_INLINE void collide_group(const C& collision, std::array<V, C::q>& f, const Density& density, std::size_t row,
                   std::size_t row_site, long long x0, int valid) {
    using T = typename value_traits<V>::scalar_type;
    if constexpr (requires { density.mask(); })
        if (density.mask().empty(row, x0)) return;
    const std::size_t site0 = row_site + static_cast<std::size_t>(x0);
    collision.collide(f, density_lanes<V>(density, site0, valid));
    if constexpr (requires { density.source(); })
        if (const float* source = density.source()) {
            const V strength = lanes_from<V>(source + site0, valid);
            constexpr int first = first_direction<C>;
            unroll<C::q - first>(
                [&](auto k) { f[first + k] = lbl::fma(V(T(density.share(first + k))), strength, f[first + k]); });
        }
}

/// Before half storage, each population rounded stochastically to a half (core/half.hpp), by bits
/// keyed to its site, direction and the step: the same on every instruction set, layout and
/// thread count (an add, a multiply, a shift, an add and an and per population). Other storage is
/// left as it is.
template <class T, int first, class V, std::size_t Q>
LBL_INLINE void prepare_for_storage(std::array<V, Q>& f, std::size_t site0, std::uint32_t step_key) {
    if constexpr (std::is_same_v<T, half>) {
        using K = typename value_traits<V>::key_type;
        constexpr auto q = static_cast<std::uint32_t>(Q);
        const K site_keys = value_traits<V>::lane_keys(static_cast<std::uint32_t>(site0) * q, q) ^ K(step_key);
        unroll<static_cast<int>(Q) - first>([&](auto k) {
            constexpr int i = first + k;
            f[i] = value_traits<V>::dither_for_half(f[i], site_keys, static_cast<std::uint32_t>(i));
        });
    }
}

template <class V, class Lat>
std::array<V, Lat::q> inflow_values(const Lat& lattice) {
    using S = typename value_traits<V>::scalar_type;
    std::array<V, Lat::q> inflow;
    for (int i = 0; i < Lat::q; ++i) inflow[i] = V(static_cast<S>(lattice.inflow()[i]));
    return inflow;
}

/// Where the populations of one row stream from and to, per direction i: `from` the row (-1 where
/// the light enters from outside: the inflow), the x offset and the slot read at each site x;
/// `to` the row (-1 where it leaves through an open face), offset and slot written. Each step (two
/// buffers, or in place either way) is a choice of these; the row's collisions are then one code
/// for all, on every layout.
template <std::size_t Q>
struct RowStreams {
    std::array<long long, Q> from_row{}, to_row{};
    std::array<int, Q> from_dx{}, from_slot{}, to_dx{}, to_slot{};
};

/// Streams and collides one row: every group of lanes<V> sites from x0 loads direction i at
/// x0 + from_dx[i] of row from_row[i] (the inflow where that is -1), collides, and stores at
/// x0 + to_dx[i] of row to_row[i] (nowhere where -1); the last, partial group stores its valid
/// lanes alone (past the row end they would land on real sites of a pushing step). Directions
/// before `first` are neither loaded nor stored. Out of line: each collision's update is
/// compiled once per value type, layout and storage, for every step.
template <class V, int first, class C, class Density, class Map, class T, std::size_t Q>
[[gnu::noinline]] void stream_collide_row(const C& collision, const Density& density, const Map& map,
                                          const T* source, T* target, const RowStreams<Q>& s,
                                          const std::array<V, Q>& inflow, std::size_t row, long long nx,
                                          std::uint32_t step_key) {
    constexpr int W = lanes<V>;
    // Where a direction's sites of a row lie one after the other (SoA), each is read and written
    // through a pointer to its x = 0, taken once a row: no index arithmetic per group.
    constexpr bool consecutive = requires { requires Map::consecutive_x; };
    std::array<const T*, Q> from{};
    std::array<T*, Q> to{};
    if constexpr (consecutive)
        for (std::size_t i = first; i < Q; ++i) {
            if (s.from_row[i] >= 0)
                from[i] = source + map.index(static_cast<std::size_t>(s.from_row[i]), s.from_dx[i], s.from_slot[i]);
            if (s.to_row[i] >= 0)
                to[i] = target + map.index(static_cast<std::size_t>(s.to_row[i]), s.to_dx[i], s.to_slot[i]);
        }
    const std::size_t row_site = row * static_cast<std::size_t>(nx);
    for (long long x0 = 0; x0 < nx; x0 += W) {
        std::array<V, Q> f;
        unroll<static_cast<int>(Q)>([&](auto i) {
            if constexpr (i < first) f[i] = V(0);
            else if constexpr (consecutive) f[i] = from[i] ? value_traits<V>::load(from[i] + x0) : inflow[i];
            else
                f[i] = s.from_row[i] < 0 ? inflow[i]
                                         : map.template load<V>(source, static_cast<std::size_t>(s.from_row[i]),
                                                                x0 + s.from_dx[i], s.from_slot[i]);
        });
        const int valid = static_cast<int>(std::min<long long>(W, nx - x0));
        collide_group(collision, f, density, row, row_site, x0, valid);
        prepare_for_storage<T, first>(f, row_site + static_cast<std::size_t>(x0), step_key);
        if (valid == W) {
            unroll<static_cast<int>(Q) - first>([&](auto k) {
                constexpr int i = first + k;
                if constexpr (consecutive) {
                    if (to[i]) value_traits<V>::store(to[i] + x0, f[i]);
                } else if (s.to_row[i] >= 0) {
                    map.template store<V>(target, static_cast<std::size_t>(s.to_row[i]), x0 + s.to_dx[i],
                                          s.to_slot[i], f[i]);
                }
            });
        } else {
            alignas(64) std::array<std::array<compute_type_t<T>, W>, Q> lane;
            unroll<static_cast<int>(Q) - first>([&](auto k) {
                if constexpr (W == 1) lane[first + k][0] = f[first + k];
                else f[first + k].store_aligned(lane[first + k].data());
            });
            for (std::size_t i = first; i < Q; ++i) {
                if (s.to_row[i] < 0) continue;
                const auto to = static_cast<std::size_t>(s.to_row[i]);
                for (int l = 0; l < valid; ++l)
                    target[map.index(to, x0 + s.to_dx[i] + l, s.to_slot[i])] = static_cast<T>(lane[i][l]);
            }
        }
    }
}

/// The two-buffer step: pull from the current buffer (slot i of r - c_i), collide, write slot i of
/// r in the next one.
template <class V, class Lat, class C, class Density>
void pull_step(Lat& lattice, const C& collision, const Density& density) {
    using D = typename Lat::descriptor;
    using T = typename Lat::value_type;
    constexpr int first = first_direction<C>;
    const Extents e = lattice.extents();
    fill_x_halo(lattice, false);
    const Boundaries b = lattice.boundaries();
    const auto& map = lattice.mapping();
    const T* cur = lattice.populations().data();
    T* next = lattice.next_populations().data();
    const std::uint32_t step_key = dither_step_key(lattice.steps());
    const auto inflow = inflow_values<V>(lattice);
    const long long rows = e.ny * e.nz;

#pragma omp parallel for schedule(static) if (parallel_rows(e))
    for (long long r = 0; r < rows; ++r) {
        const auto source_row = neighbour_rows<D>(e, b, r % e.ny, r / e.ny, -1);
        const auto row = static_cast<std::size_t>(r);
        RowStreams<D::q> s;
        for (int i = 0; i < D::q; ++i) {
            s.from_row[i] = source_row[i];
            s.from_dx[i] = -lbl::detail::velocity<D>(i, 0);
            s.from_slot[i] = s.to_slot[i] = i;
            s.to_row[i] = r;
        }
        stream_collide_row<V, first>(collision, density, map, cur, next, s, inflow, row, e.nx, step_key);
    }
}

/// After an in-place push: what was pushed into the x halo folded back across a periodic face, and
/// the sites on open faces given their inflow (the same for every collision).
template <class Lat>
void finish_push(Lat& lattice) {
    using D = typename Lat::descriptor;
    using T = typename Lat::value_type;
    constexpr int q = D::q;
    const Extents e = lattice.extents();
    const Boundaries b = lattice.boundaries();
    const auto& map = lattice.mapping();
    T* buffer = lattice.populations().data();
    const long long rows = e.ny * e.nz;

#pragma omp parallel for schedule(static) if (parallel_rows(e))
    for (long long r = 0; r < rows; ++r) {
        const auto row = static_cast<std::size_t>(r);
        const long long y = r % e.ny, z = r / e.ny;
        for (int i = 0; i < q; ++i) {
            const int c[3] = {lbl::detail::velocity<D>(i, 0), lbl::detail::velocity<D>(i, 1),
                              lbl::detail::velocity<D>(i, 2)};
            if (c[0] != 0 && b.is_periodic(0)) {  // pushed past one face, enters through the other
                const long long halo = c[0] > 0 ? e.nx : -1, image = c[0] > 0 ? 0 : e.nx - 1;
                buffer[map.index(row, image, i)] = buffer[map.index(row, halo, i)];
            }
            const T in = lattice.inflow()[i];
            if (c[0] != 0 && !b.is_periodic(0)) buffer[map.index(row, c[0] > 0 ? 0 : e.nx - 1, i)] = in;
            const bool face_y = c[1] != 0 && !b.is_periodic(1) && y == (c[1] > 0 ? 0 : e.ny - 1);
            const bool face_z = c[2] != 0 && !b.is_periodic(2) && z == (c[2] > 0 ? 0 : e.nz - 1);
            if (face_y || face_z)
                for (long long x = 0; x < e.nx; ++x) buffer[map.index(row, x, i)] = in;
        }
    }
}

/// In place, from an even step count: read the swapped slots of r - c_i (what streams into r),
/// collide, write slot i of r + c_i (streaming the result). Then fold what was pushed into the
/// x halo back across a periodic face, and give sites on open faces their inflow.
template <class V, class Lat, class C, class Density>
void in_place_neighbour_step(Lat& lattice, const C& collision, const Density& density) {
    using D = typename Lat::descriptor;
    using T = typename Lat::value_type;
    constexpr int first = first_direction<C>;
    const Extents e = lattice.extents();
    fill_x_halo(lattice, true);
    const Boundaries b = lattice.boundaries();
    const auto& map = lattice.mapping();
    T* buffer = lattice.populations().data();
    const auto inflow = inflow_values<V>(lattice);
    const std::uint32_t step_key = dither_step_key(lattice.steps());
    const long long rows = e.ny * e.nz;

#pragma omp parallel for schedule(static) if (parallel_rows(e))
    for (long long r = 0; r < rows; ++r) {
        const auto source_row = neighbour_rows<D>(e, b, r % e.ny, r / e.ny, -1);
        const auto target_row = neighbour_rows<D>(e, b, r % e.ny, r / e.ny, +1);
        const auto row = static_cast<std::size_t>(r);
        RowStreams<D::q> s;
        for (int i = 0; i < D::q; ++i) {
            const int cx = lbl::detail::velocity<D>(i, 0);
            s.from_row[i] = source_row[i];
            s.from_dx[i] = -cx;
            s.from_slot[i] = D::opposite[i];
            s.to_row[i] = target_row[i];
            s.to_dx[i] = cx;
            s.to_slot[i] = i;
        }
        stream_collide_row<V, first>(collision, density, map, buffer, buffer, s, inflow, row, e.nx, step_key);
    }
    finish_push(lattice);
}

/// In place, from an odd step count: collide each site where it is and write its slots swapped.
template <class V, class Lat, class C, class Density>
void in_place_local_step(Lat& lattice, const C& collision, const Density& density) {
    using D = typename Lat::descriptor;
    using T = typename Lat::value_type;
    constexpr int first = first_direction<C>;
    const Extents e = lattice.extents();
    const auto& map = lattice.mapping();
    T* buffer = lattice.populations().data();
    const auto inflow = inflow_values<V>(lattice);  // unread: every source is in the lattice
    const std::uint32_t step_key = dither_step_key(lattice.steps());
    const long long rows = e.ny * e.nz;

#pragma omp parallel for schedule(static) if (parallel_rows(e))
    for (long long r = 0; r < rows; ++r) {
        const auto row = static_cast<std::size_t>(r);
        RowStreams<D::q> s;
        for (int i = 0; i < D::q; ++i) {
            s.from_row[i] = s.to_row[i] = r;
            s.from_slot[i] = i;
            s.to_slot[i] = D::opposite[i];
        }
        stream_collide_row<V, first>(collision, density, map, buffer, buffer, s, inflow, row, e.nx, step_key);
    }
}

}  // namespace detail

template <class Density>
void check_density_extents(const Density& density, const Extents& e) {
    if constexpr (!std::is_same_v<Density, UniformDensity>) {
        const Extents de = density.extents();
        if (de.nx != e.nx || de.ny != e.ny || de.nz != e.nz)
            throw std::invalid_argument("density field size does not match the lattice size");
    }
}

/// One lattice step: stream and collide every site, with the lattice's streaming pattern.
template <class Exec = simd, Descriptor D, Layout L, PopulationType T, streaming::Pattern S, Collision C,
          class Density = UniformDensity>
requires std::is_same_v<typename C::descriptor, D>
void stream_collide(Lattice<D, L, T, S>& lattice, const C& collision, const Density& density = {}) {
    using V = typename Exec::template value<compute_type_t<T>>;
    static_assert(lanes<V> <= static_cast<int>(RowGeometry::max_lanes), "SIMD groups wider than the row padding");
    check_density_extents(density, lattice.extents());
    if constexpr (std::is_same_v<S, streaming::two_buffer>) detail::pull_step<V>(lattice, collision, density);
    else if (lattice.steps() % 2 == 0) detail::in_place_neighbour_step<V>(lattice, collision, density);
    else detail::in_place_local_step<V>(lattice, collision, density);
    lattice.swap_buffers();
}

}  // namespace cpu
}  // namespace lbl
