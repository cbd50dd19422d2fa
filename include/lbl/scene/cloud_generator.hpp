#pragma once
// A cloud density generator in the seed's two stages (Nagel & Raschke 1992,
// with the stochastic extension of Dobashi et al. 2000).
//
// Micro-structure: a cellular automaton with three booleans per cell, hum
// (vapour), act (phase transition) and cld (cloud):
//   hum' = hum and not act,   cld' = cld or act,   act' = not act and hum and f_act,
// f_act the or of act at the neighbours +-1 and +-2 along the horizontal axes x
// and y, and -1 and -2 below along z: a transition spreads sideways and up,
// never down.
// Macro-structure: ellipsoids set, per cell, the probabilities with which each
// step re-seeds vapour (p_hum) and activation (p_act), highest at an
// ellipsoid's centre, and with which cloud dies out (p_ext), highest outside.
// The binary cld is averaged over the last `time_window` steps and a box of
// radius `smoothing_radius`, and scaled to a maximum of 1: a continuous
// density in [0, 1]. The random stream is seeded: one seed, one cloud.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "lbl/core/density_field.hpp"
#include "lbl/core/system_memory.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::scene {

struct Ellipsoid {
    std::array<double, 3> centre{0.5, 0.5, 0.5};  ///< in fractions of the lattice edges
    std::array<double, 3> radii{0.3, 0.3, 0.2};   ///< in fractions of the lattice edges
};

struct CloudParameters {
    Extents extents{64, 64, 64};
    std::vector<Ellipsoid> ellipsoids{Ellipsoid{}};
    int steps = 40;            ///< automaton steps
    int time_window = 8;       ///< last steps averaged
    int smoothing_radius = 1;  ///< box filter radius in cells
    double p_hum = 0.1;        ///< vapour re-seeding at an ellipsoid's centre, per step
    double p_act = 0.001;      ///< activation re-seeding at an ellipsoid's centre, per step
    double p_ext = 0.1;        ///< cloud extinction outside the ellipsoids, per step
    std::uint64_t seed = 1;

    void validate() const {
        extents.validate();
        require_positive("steps", steps);
        require_in_range("time_window", time_window, Range{1.0, double(steps)});
        require_in_range("smoothing_radius", smoothing_radius, Range{0.0, 16.0});
        require_in_range("p_hum", p_hum, Range{0.0, 1.0});
        require_in_range("p_act", p_act, Range{0.0, 1.0});
        require_in_range("p_ext", p_ext, Range{0.0, 1.0});
        for (const Ellipsoid& e : ellipsoids)
            for (int a = 0; a < 3; ++a) require_in_range("ellipsoid radius", e.radii[a], Range{0.0, 1.0, Bound::open});
    }
};

/// A cumulus: a wide flat base and three towers rising from it, filling the
/// lattice's middle; the default cloud of the lbl-cloud tool.
inline CloudParameters cumulus(Extents extents, std::uint64_t seed = 1) {
    CloudParameters p;
    p.extents = extents;
    p.seed = seed;
    p.ellipsoids = {
        Ellipsoid{{0.50, 0.50, 0.34}, {0.40, 0.30, 0.12}}, Ellipsoid{{0.38, 0.46, 0.48}, {0.20, 0.20, 0.20}},
        Ellipsoid{{0.60, 0.54, 0.52}, {0.20, 0.19, 0.24}}, Ellipsoid{{0.50, 0.50, 0.64}, {0.14, 0.14, 0.16}}};
    p.p_act = 0.005;
    return p;
}

/// The automaton's state, exposed so that its rules can be tested on their own.
struct CloudAutomaton {
    Extents extents;
    std::vector<std::uint8_t> hum, act, cld;

    explicit CloudAutomaton(Extents e) : extents(e), hum(e.sites()), act(e.sites()), cld(e.sites()) {}

    /// One application of the Nagel-Raschke rules (no randomness).
    void step() {
        const Extents e = extents;
        std::vector<std::uint8_t> next_act(act.size());
        auto at = [&](long long x, long long y, long long z) -> std::uint8_t {
            if (x < 0 || y < 0 || z < 0 || x >= e.nx || y >= e.ny || z >= e.nz) return 0;
            return act[e.site(x, y, z)];
        };
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) {
                    const bool f_act = at(x - 1, y, z) || at(x + 1, y, z) || at(x - 2, y, z) || at(x + 2, y, z) ||
                                       at(x, y - 1, z) || at(x, y + 1, z) || at(x, y - 2, z) || at(x, y + 2, z) ||
                                       at(x, y, z - 1) || at(x, y, z - 2);
                    const std::size_t s = e.site(x, y, z);
                    next_act[s] = !act[s] && hum[s] && f_act;
                }
        for (std::size_t s = 0; s < act.size(); ++s) {
            hum[s] = hum[s] && !act[s];
            cld[s] = cld[s] || act[s];
        }
        act.swap(next_act);
    }
};

/// Weight in [0, 1] of a cell inside the ellipsoids: 1 at a centre, 0 on and outside the surface.
inline double ellipsoid_weight(const CloudParameters& p, long long x, long long y, long long z) {
    const double pos[3] = {(x + 0.5) / p.extents.nx, (y + 0.5) / p.extents.ny, (z + 0.5) / p.extents.nz};
    double w = 0.0;
    for (const Ellipsoid& e : p.ellipsoids) {
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) d2 += std::pow((pos[a] - e.centre[a]) / e.radii[a], 2);
        if (d2 < 1.0) w = std::max(w, 1.0 - d2);
    }
    return w;
}

/// What generate_cloud holds per site while it runs: the automaton's three states and the next
/// one, the weights, the average and the result.
inline constexpr double generator_bytes_per_site = 4 * sizeof(std::uint8_t) + sizeof(double) + 2 * sizeof(float);

inline DensityField<float> generate_cloud(const CloudParameters& p) {
    p.validate();
    const Extents e = p.extents;
    require_memory(
        "generating a " + std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz) + " cloud",
        double(e.sites()) * generator_bytes_per_site);
    CloudAutomaton automaton(e);
    std::vector<double> weight(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) weight[e.site(x, y, z)] = ellipsoid_weight(p, x, y, z);

    std::mt19937_64 rng(p.seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::vector<float> average(e.sites(), 0.0f);
    for (int t = 0; t < p.steps; ++t) {
        automaton.step();
        for (std::size_t s = 0; s < e.sites(); ++s) {
            const double w = weight[s];
            if (automaton.cld[s] && uniform(rng) < p.p_ext * (1.0 - w)) automaton.cld[s] = 0;
            if (uniform(rng) < p.p_hum * w) automaton.hum[s] = 1;
            if (uniform(rng) < p.p_act * w) automaton.act[s] = 1;
        }
        if (t >= p.steps - p.time_window)
            for (std::size_t s = 0; s < e.sites(); ++s) average[s] += automaton.cld[s] ? 1.0f / p.time_window : 0.0f;
    }

    // Box filter, then scaled to a maximum of 1.
    std::vector<float> density(e.sites(), 0.0f);
    const long long r = p.smoothing_radius;
    float peak = 0.0f;
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                double sum = 0.0;
                int count = 0;
                for (long long dz = -r; dz <= r; ++dz)
                    for (long long dy = -r; dy <= r; ++dy)
                        for (long long dx = -r; dx <= r; ++dx) {
                            const long long sx = x + dx, sy = y + dy, sz = z + dz;
                            ++count;
                            if (sx < 0 || sy < 0 || sz < 0 || sx >= e.nx || sy >= e.ny || sz >= e.nz) continue;
                            sum += average[e.site(sx, sy, sz)];
                        }
                const float v = static_cast<float>(sum / count);
                density[e.site(x, y, z)] = v;
                peak = std::max(peak, v);
            }
    if (peak > 0.0f)
        for (float& v : density) v = std::min(1.0f, v / peak);
    return DensityField<float>(e, std::move(density));
}

}  // namespace lbl::scene
