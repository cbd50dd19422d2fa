#pragma once
// What lighting a scene holds in host memory at its peak, part by part, known
// before anything is allocated: so that a lattice that cannot fit is refused
// with both numbers and the largest lattice of its shape that fits, instead of
// failing inside an allocation. The parts follow light_scene (lighting.hpp):
// the scattered light's run (its lattice, the sun's first-collision source
// where the physical model marches the sun) and the uncollided light's run
// after it (a second lattice while the first run's fields are held).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lbl/core/extents.hpp"
#include "lbl/core/half.hpp"
#include "lbl/core/system_memory.hpp"
#include "lbl/layout/block_mask.hpp"
#include "lbl/scene/cpu_lattice.hpp"
#include "lbl/scene/kernel.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/truncation.hpp"

namespace lbl::scene {

/// Bytes by part; the total is what is held at once. `result`: what the lighting's result (the
/// Illumination) still holds once its lattices are gone.
struct MemoryEstimate {
    std::vector<std::pair<std::string, double>> parts;
    double result = 0.0;

    void add(std::string_view what, double bytes) {
        if (bytes > 0.0) parts.emplace_back(what, bytes);
    }
    [[nodiscard]] double total() const {
        double t = 0.0;
        for (const auto& p : parts) t += p.second;
        return t;
    }
    /// "populations 1.2 GB, fluence 67 MB, ...".
    [[nodiscard]] std::string describe() const {
        std::string s;
        for (const auto& [what, bytes] : parts) s += (s.empty() ? "" : ", ") + what + " " + format_bytes(bytes);
        return s;
    }
};

namespace detail {

template <class F>
decltype(auto) with_descriptor(LatticeKind l, F&& f) {
    if (l == LatticeKind::d3q27) return f(typename descriptor_of<LatticeKind::d3q27>::type{});
    return f(typename descriptor_of<LatticeKind::d3q19>::type{});
}

/// Host bytes of one lattice of a scene kernel: the CPU's populations, or on GL the host copy made
/// to upload them and to read them back.
inline double lattice_bytes(LatticeKind l, BackendKind backend, const Extents& e, Storage storage = Storage::float32) {
    return with_descriptor(l, [&](auto d) {
        using D = decltype(d);
        if (backend == BackendKind::cpu)
            return storage == Storage::float16 ? CpuLattice<D, half>::bytes(e) : CpuLattice<D>::bytes(e);
        return double(sizeof(float)) * double(D::q) * e.site_count();
    });
}

/// Whether the scene's sun shines along one of its lattice's velocities: then split_sun gives it to
/// that velocity alone (no other split deviates less).
inline bool sun_along_a_velocity(const Scene& scene) {
    const auto u = scene.sun.unit_direction();
    return with_descriptor(scene.lattice, [&](auto d) {
        using D = decltype(d);
        for (int i = 0; i < D::q; ++i) {
            const double c[3] = {double(D::c[i][0]), double(D::c[i][1]), double(D::c[i][2])};
            const double dot = c[0] * u[0] + c[1] * u[1] + c[2] * u[2];
            const double cross = std::hypot(c[1] * u[2] - c[2] * u[1], c[2] * u[0] - c[0] * u[2],
                                            c[0] * u[1] - c[1] * u[0]);
            if (dot > 0.0 && cross <= 1e-12 * dot) return true;
        }
        return false;
    });
}

}  // namespace detail

/// Which of the lighting's optional parts a run makes (LightingSettings' flags, lighting.hpp).
struct LightingParts {
    bool uncollided = true;              ///< the sun's uncollided light
    bool directional = true;             ///< the light by direction, where the lattice's phase is anisotropic
    Storage storage = Storage::float32;  ///< the scattered light's populations
    bool sweeps = false;   ///< solved by sweeps (scene/sweep_solver.hpp): two buffers of float populations
    int coarse_cells = 0;  ///< the sweeps' coarse cell edge in sites (0: no coarse balance)
};

/// The lattice a lighting will run: its extents, and whether the scene has a density field (a
/// homogeneous scene's kernels hold a field of ones instead).
struct LatticeShape {
    Extents extents;
    bool density_field = true;
};

/// What light_scene (lighting.hpp) holds at its peak in host memory on `backend` for `scene`'s
/// medium, lattice and sun on a lattice of `shape`; nothing is allocated. The density field itself,
/// the caller's, is not counted. On GL the populations live in GPU memory as well.
inline MemoryEstimate lighting_memory(const Scene& scene, LightingParts settings, BackendKind backend,
                                      const LatticeShape& shape) {
    const Extents& e = shape.extents;
    const double sites = e.site_count(), field = double(sizeof(float)) * sites;
    const int q = detail::with_descriptor(scene.lattice, [](auto d) { return decltype(d)::q; });
    // The sweeps keep the field before the step beside the one they sweep, Lambda_ii per site for
    // up to four classes of direction, and two density fields.
    const double sweeper = 2.0 * detail::lattice_bytes(scene.lattice, backend, e) + 6.0 * field;
    // Their coarse balance: per cell, three balances and the unit transfers (27 neighbours each),
    // the multigrid's stencils on every level and the solver's vectors, about 170 doubles.
    const int b = settings.coarse_cells;
    const double cells = b > 0 ? double((e.nx + b - 1) / b) * double((e.ny + b - 1) / b) * double((e.nz + b - 1) / b)
                               : 0.0;
    const double coarse = settings.sweeps ? 170.0 * sizeof(double) * cells : 0.0;
    const double lattice = settings.sweeps ? sweeper
                                           : detail::lattice_bytes(scene.lattice, backend, e, settings.storage);
    const double uncollided_lattice = settings.sweeps ? sweeper : detail::lattice_bytes(scene.lattice, backend, e);
    // Per kernel: a field of ones for a homogeneous scene, and on the CPU the empty-block mask.
    const double ones = shape.density_field ? 0.0 : field;
    const double mask = backend == BackendKind::cpu
                            ? double(e.ny) * double(e.nz) *
                                  double((e.nx + BlockMask::block_sites - 1) / BlockMask::block_sites)
                            : 0.0;
    const bool directional = settings.directional && !lattice_medium(scene).medium.isotropic();
    const double by_direction = directional ? double(q) * field : 0.0;
    // The uncollided light's by direction: the directions the sun enters on, up to three.
    const double by_sun_direction = directional ? 3.0 * field : 0.0;
    const bool sun = scene.sun.intensity > 0.0;
    // As light_scene decides: the physical model takes the sun as a source where it enters on
    // more than one direction, i.e. unless it shines along a velocity; otherwise the uncollided
    // light has a lattice run of its own.
    const bool source = sun && scene.medium.model == Model::physical && !detail::sun_along_a_velocity(scene);
    const bool uncollided_run = !source && settings.uncollided;
    auto scattered_run = [&](bool source) {
        MemoryEstimate m;
        m.add("populations", lattice);
        m.add("coarse balance", coarse);
        m.add("density of ones", ones);
        m.add("empty-block mask", mask);
        // The marched beam's fluence and source strength, and the stepper's copy of the source.
        if (source) m.add("sun source", 3.0 * field);
        m.add("fluence", field);
        m.add("fluence by direction", by_direction);
        return m;
    };
    auto uncollided_lattice_run = [&]() {
        MemoryEstimate m;
        m.add("populations", uncollided_lattice);  // the uncollided light's, in float
        m.add("density of ones", 2.0 * ones);
        m.add("empty-block mask", 2.0 * mask);
        m.add("fluence", 2.0 * field);
        // The scattered run's, and the uncollided light's.
        if (directional) m.add("fluence by direction", by_direction + by_sun_direction);
        return m;
    };
    MemoryEstimate peak = scattered_run(source);
    if (uncollided_run && uncollided_lattice_run().total() > peak.total()) peak = uncollided_lattice_run();
    // The fluence, the uncollided fluence and, by direction, both.
    const bool uncollided = source || uncollided_run;
    peak.result = (uncollided ? 2.0 : 1.0) * field + by_direction + (uncollided ? by_sun_direction : 0.0);
    return peak;
}

/// The largest extents of the same proportions whose bytes(extents) fit in `available`; {0, 0, 0}
/// where not even one site does.
template <class Bytes>
Extents largest_fitting_extents(const Extents& e, Bytes&& bytes, double available) {
    const long long longest = std::max({e.nx, e.ny, e.nz});
    auto scaled = [&](long long n) {
        // a n / longest, rounded, in double: a n itself overflows 64 bits past 3e9 sites an edge.
        auto axis = [&](long long a) {
            return std::max<long long>(1, std::llround(double(a) * double(n) / double(longest)));
        };
        return Extents{axis(e.nx), axis(e.ny), axis(e.nz)};
    };
    long long lo = 0, hi = longest;  // bytes(scaled(lo)) fits (lo = 0: nothing), scaled(hi) may not
    if (bytes(scaled(hi)) <= available) return e;
    while (hi - lo > 1) {
        const long long mid = lo + (hi - lo) / 2;
        (bytes(scaled(mid)) <= available ? lo : hi) = mid;
    }
    return lo == 0 ? Extents{0, 0, 0} : scaled(lo);
}

/// "512 x 512 x 256".
inline std::string to_string(const Extents& e) {
    return std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz);
}

/// lighting_memory on the scene's own extents and density.
inline MemoryEstimate lighting_memory(const Scene& scene, LightingParts settings, BackendKind backend) {
    return lighting_memory(scene, settings, backend, LatticeShape{scene.extents, scene.density.has_value()});
}

/// Bytes a caller holds beside the lighting: during the whole run (its density field), and only
/// beside the lighting's result, once the lattices are gone (a renderer's copies of the light, an
/// image); each some per site and some fixed.
struct OtherMemory {
    double per_site = 0.0, fixed = 0.0;
    double after_per_site = 0.0, after_fixed = 0.0;

    /// The most held at once with a lighting that needs `lighting` on `sites` sites.
    [[nodiscard]] double peak_with(const MemoryEstimate& lighting, double sites) const {
        const double during = per_site * sites + fixed;
        return during + std::max(lighting.total(), lighting.result + after_per_site * sites + after_fixed);
    }
};

/// Refuses (MemoryRefused) a lighting of `scene` on a lattice of `shape` that needs, with `other`,
/// more memory than is available, naming both numbers, the parts and the largest lattice of the
/// same proportions that fits.
inline void require_lighting_memory(const Scene& scene, LightingParts settings, BackendKind backend,
                                    const LatticeShape& shape, OtherMemory other = {},
                                    double available = available_memory_bytes()) {
    auto total = [&](const Extents& e) {
        return other.peak_with(lighting_memory(scene, settings, backend, LatticeShape{e, shape.density_field}),
                               e.site_count());
    };
    const double need = total(shape.extents);
    if (need <= available) return;
    const MemoryEstimate parts = lighting_memory(scene, settings, backend, shape);
    const double besides = need - parts.total();  // beside the lattices, or after them where more
    const Extents fits = largest_fitting_extents(shape.extents, total, available);
    const std::string hint = fits.sites() > 0 ? "the largest lattice of its proportions that fits is " + to_string(fits)
                                              : "not even a lattice of one site fits";
    require_memory("lighting a " + to_string(shape.extents) + " lattice (" + parts.describe() +
                       (besides > 0.0 ? "; " + format_bytes(besides) + " besides" : std::string()) + ")",
                   need, hint, available);
}

/// require_lighting_memory on the scene's own extents and density.
inline void require_lighting_memory(const Scene& scene, LightingParts settings, BackendKind backend) {
    require_lighting_memory(scene, settings, backend, LatticeShape{scene.extents, scene.density.has_value()});
}

}  // namespace lbl::scene
