#pragma once
// The site numbering and the pull, written once over an integer type, as each
// layout's index is: the CPU kernel instantiates them with long long (per row:
// the source rows and the x halo), the GPU scaffolding with codegen::Int, which
// prints them as GLSL.
//
// The pull of direction i at site r reads site r - c_i: on a periodic axis
// wrapped to the opposite face, beyond an open face the lattice's inflow.
#include <array>
#include <concepts>
#include <utility>

#include "lbl/core/extents.hpp"

namespace lbl {

/// condition ? x : y for built-in integers (codegen::select records it for the symbolic ones).
template <std::integral T>
constexpr T select(bool condition, T x, T y) {
    return condition ? x : y;
}

/// The boolean type of an integer type's comparisons: bool, or the symbolic codegen::Bool.
template <class Int>
using boolean_of = decltype(std::declval<Int>() < std::declval<Int>());

/// Where a pull reads along one axis: the position x - c wrapped into [0, n) (so it is a site even
/// beyond an open face), and whether x - c lies beyond a face of an open axis.
template <class Int>
struct AxisPull {
    Int position;
    boolean_of<Int> outside;
};

template <class Int>
AxisPull<Int> pull_along(const Int& x, const Int& c, long long n, bool periodic) {
    // Velocities lie in the unit cube, so s lies in [-1, n]: at most one face away. Selects, not a
    // division: the CPU kernel calls this per row and direction. An axis of one site is position 0
    // throughout, which leaves generated code nothing to compute.
    const Int s = x - c;
    const boolean_of<Int> below = s < 0, above = s >= n;
    AxisPull<Int> pull{n == 1 ? Int(0) : select(below, Int(s + n), select(above, Int(s - n), s)), false};
    if (!periodic) pull.outside = below || above;
    return pull;
}

/// Where the pull of velocity c at site r reads: the site r - c, wrapped on every axis, and whether
/// it lies beyond an open face (the population is then the inflow).
template <class Int>
struct Pull {
    std::array<Int, 3> source;
    boolean_of<Int> outside;
};

template <class Int>
Pull<Int> pull_source(const std::array<Int, 3>& r, const std::array<Int, 3>& c, const Extents& e, const Boundaries& b) {
    Pull<Int> pull{{}, false};
    for (int a = 0; a < 3; ++a) {
        const AxisPull<Int> along = pull_along(r[a], c[a], e[a], b.is_periodic(a));
        pull.source[a] = along.position;
        pull.outside = pull.outside || along.outside;
    }
    return pull;
}

/// The number of the site at r: x fastest, then y, then z (Extents::site).
template <class Int>
Int site_number(const std::array<Int, 3>& r, const Extents& e) {
    return (r[2] * e.ny + r[1]) * e.nx + r[0];
}

/// The coordinates of site number `site`.
template <class Int>
std::array<Int, 3> site_coordinates(const Int& site, const Extents& e) {
    const Int row = site / e.nx;
    return {site % e.nx, row % e.ny, row / e.ny};
}

}  // namespace lbl
