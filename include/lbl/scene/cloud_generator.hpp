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
// density in [0, 1]. The random numbers are counter-based (CloudRandom): one seed,
// one cloud, however the lattice is cut in parts (generate_cloud_part).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <vector>

#include "lbl/core/density_field.hpp"
#include "lbl/core/domain.hpp"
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

/// The automaton's state over a part of the lattice, exposed so that its rules can be tested on
/// their own: hum and cld over the `owned` sites, act over them and the two sites around them that
/// the rules read (`reach`), outside the lattice never active.
struct CloudAutomaton {
    static constexpr long long reach_width = 2;
    Extents extents;  ///< the whole lattice
    Region owned, reach;
    std::vector<std::uint8_t> hum, act, cld;

    explicit CloudAutomaton(Extents e) : CloudAutomaton(e, Region::whole(e)) {}
    CloudAutomaton(Extents e, Region part)
        : extents(e),
          owned(part),
          reach(part.grown(reach_width, e)),
          hum(part.extents().sites()),
          act(reach.extents().sites()),
          cld(part.extents().sites()) {}

    /// One application of the Nagel-Raschke rules (no randomness) to the owned sites; act around
    /// them is read as it stands.
    void step() {
        const Extents o = owned.extents(), re = reach.extents();
        const std::ptrdiff_t sy = re.nx, sz = re.nx * re.ny;
        std::vector<std::uint8_t> next_act(o.sites());
        // reach is cut only at the lattice's faces: beyond them nothing is active.
        auto inside = [&](long long c, std::size_t a) { return c >= reach.begin[a] && c < reach.end[a]; };
#pragma omp parallel for schedule(static)
        for (long long z = owned.begin[2]; z < owned.end[2]; ++z)
            for (long long y = owned.begin[1]; y < owned.end[1]; ++y) {
                const bool ym1 = inside(y - 1, 1), ym2 = inside(y - 2, 1), yp1 = inside(y + 1, 1),
                           yp2 = inside(y + 2, 1), zm1 = inside(z - 1, 2), zm2 = inside(z - 2, 2);
                const std::uint8_t* row = act.data() + reach.site(owned.begin[0], y, z);
                const std::size_t s0 = owned.site(owned.begin[0], y, z);
                for (long long i = 0; i < o.nx; ++i) {
                    const long long x = owned.begin[0] + i;
                    const std::uint8_t* a = row + i;
                    const bool f_act = (inside(x - 1, 0) && a[-1]) || (inside(x + 1, 0) && a[1]) ||
                                       (inside(x - 2, 0) && a[-2]) || (inside(x + 2, 0) && a[2]) || (ym1 && a[-sy]) ||
                                       (yp1 && a[sy]) || (ym2 && a[-2 * sy]) || (yp2 && a[2 * sy]) || (zm1 && a[-sz]) ||
                                       (zm2 && a[-2 * sz]);
                    const std::size_t s = s0 + std::size_t(i);
                    next_act[s] = !a[0] && hum[s] && f_act;
                }
            }
#pragma omp parallel for schedule(static)
        for (long long z = owned.begin[2]; z < owned.end[2]; ++z)
            for (long long y = owned.begin[1]; y < owned.end[1]; ++y) {
                std::uint8_t* a = act.data() + reach.site(owned.begin[0], y, z);
                const std::size_t s0 = owned.site(owned.begin[0], y, z);
                for (std::size_t i = 0; i < std::size_t(o.nx); ++i) {
                    const std::size_t s = s0 + i;
                    hum[s] = hum[s] && !a[i];
                    cld[s] = cld[s] || a[i];
                    a[i] = next_act[s];
                }
            }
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

namespace detail {
inline constexpr std::uint64_t golden_gamma = 0x9e3779b97f4a7c15ULL;
/// SplitMix64's output function: a bijection of 64-bit words that mixes every bit into every other.
inline std::uint64_t mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
}  // namespace detail

/// The generator's random numbers, counter-based: the number a site draws is a function of the
/// seed, the step, the draw (0 extinction, 1 vapour, 2 activation) and the site's index in the
/// whole lattice, so that any part of the lattice draws what the whole would, in any order and on
/// any number of threads or ranks. Each (seed, step, draw) has a SplitMix64 stream of its own,
/// read at the site's position; uniform in [0, 1) with 53 bits.
class CloudRandom {
public:
    CloudRandom(std::uint64_t seed, int step, int draw)
        : stream_(detail::mix64(detail::mix64(seed) +
                                (std::uint64_t(step) * 3 + std::uint64_t(draw) + 1) * detail::golden_gamma)) {}
    [[nodiscard]] double operator()(std::size_t site) const {
        return double(detail::mix64(stream_ + (std::uint64_t(site) + 1) * detail::golden_gamma) >> 11) * 0x1p-53;
    }

private:
    std::uint64_t stream_;
};

/// What generate_cloud_part holds while it runs, at the most: per site of the owned sites and the
/// halos around them, the automaton's three states and the next one, the weights, the average and
/// the result.
inline double generator_bytes(const CloudParameters& p, const Region& owned, long long width) {
    constexpr double per_site = 4 * sizeof(std::uint8_t) + sizeof(double) + 2 * sizeof(float);
    const long long widest = std::max({CloudAutomaton::reach_width, (long long)p.smoothing_radius, width});
    return per_site * double(owned.grown(widest, p.extents).extents().sites());
}

/// The generated cloud's density over this part's block of `domain` grown by `width`
/// (Block::grown): the values the whole lattice's cloud has there, bit for bit, whichever parts the
/// lattice is cut in. The parts meet through the domain: each fills the fields over its block grown
/// by the rules' reach and the filter's radius with the values the other parts own there.
inline std::vector<float> generate_cloud_part(const CloudParameters& p, const Domain& domain, long long width) {
    p.validate();
    const Region owned = domain.block().owned_region();
    const bool parts = !domain.whole();
    if (domain.block().global.nx != p.extents.nx || domain.block().global.ny != p.extents.ny ||
        domain.block().global.nz != p.extents.nz)
        throw std::invalid_argument("a cloud of other extents than the domain's lattice");
    const Extents e = p.extents;
    const Region out = owned.grown(width, e);
    const long long r = p.smoothing_radius;
    const Region smoothed = owned.grown(r, e);
    require_memory(
        "generating a " + std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz) + " cloud",
        generator_bytes(p, owned, width));
    const Extents o = owned.extents();
    // Calls f(x, y, z, s, g) over the owned sites, rows in parallel: s the site in `owned`, g in the lattice.
    auto for_owned = [&](auto&& f) {
#pragma omp parallel for schedule(static)
        for (long long z = owned.begin[2]; z < owned.end[2]; ++z)
            for (long long y = owned.begin[1]; y < owned.end[1]; ++y) {
                const std::size_t s0 = owned.site(owned.begin[0], y, z), g0 = e.site(owned.begin[0], y, z);
                for (long long i = 0; i < o.nx; ++i)
                    f(owned.begin[0] + i, y, z, s0 + std::size_t(i), g0 + std::size_t(i));
            }
    };
    // The average over the last time_window steps, over the owned sites and those the box filter reads.
    std::vector<float> average(smoothed.extents().sites(), 0.0f);
    {
        CloudAutomaton automaton(e, owned);
        std::vector<double> weight(o.sites());
        for_owned([&](long long x, long long y, long long z, std::size_t s, std::size_t) {
            weight[s] = ellipsoid_weight(p, x, y, z);
        });
        for (int t = 0; t < p.steps; ++t) {
            automaton.step();
            const CloudRandom extinction(p.seed, t, 0), vapour(p.seed, t, 1), activation(p.seed, t, 2);
            const bool averaged = t >= p.steps - p.time_window;
            // A draw that cannot succeed (weight 0) is not made: the others do not depend on it.
            for_owned([&](long long x, long long y, long long z, std::size_t s, std::size_t g) {
                const double w = weight[s];
                if (automaton.cld[s] && w < 1.0 && extinction(g) < p.p_ext * (1.0 - w)) automaton.cld[s] = 0;
                if (w > 0.0) {
                    if (!automaton.hum[s] && vapour(g) < p.p_hum * w) automaton.hum[s] = 1;
                    if (activation(g) < p.p_act * w) automaton.act[automaton.reach.site(x, y, z)] = 1;
                }
                if (averaged && automaton.cld[s]) average[smoothed.site(x, y, z)] += 1.0f / float(p.time_window);
            });
            if (parts) domain.fill_halo(std::span<std::uint8_t>(automaton.act), 1, CloudAutomaton::reach_width);
        }
    }
    if (parts) domain.fill_halo(std::span<float>(average), 1, r);

    // Box filter, then scaled to a maximum of 1.
    std::vector<float> density(out.extents().sites(), 0.0f);
    float peak = 0.0f;
#pragma omp parallel for schedule(static) reduction(max : peak)
    for (long long z = owned.begin[2]; z < owned.end[2]; ++z)
        for (long long y = owned.begin[1]; y < owned.end[1]; ++y)
            for (long long x = owned.begin[0]; x < owned.end[0]; ++x) {
                double sum = 0.0;
                for (long long dz = -r; dz <= r; ++dz)
                    for (long long dy = -r; dy <= r; ++dy)
                        for (long long dx = -r; dx <= r; ++dx) {
                            const long long sx = x + dx, sy = y + dy, sz = z + dz;
                            if (sx < 0 || sy < 0 || sz < 0 || sx >= e.nx || sy >= e.ny || sz >= e.nz) continue;
                            sum += average[smoothed.site(sx, sy, sz)];
                        }
                const float v = static_cast<float>(sum / double((2 * r + 1) * (2 * r + 1) * (2 * r + 1)));
                density[out.site(x, y, z)] = v;
                peak = std::max(peak, v);
            }
    average = {};
    peak = float(domain.largest(peak));
    if (peak > 0.0f)
        for (float& v : density) v = std::min(1.0f, v / peak);
    if (parts) domain.fill_halo(std::span<float>(density), 1, width);
    return density;
}

inline DensityField<float> generate_cloud(const CloudParameters& p) {
    return DensityField<float>(p.extents, generate_cloud_part(p, OneProcess(p.extents), 0));
}

}  // namespace lbl::scene
