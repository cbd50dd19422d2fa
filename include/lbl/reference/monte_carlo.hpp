#pragma once
// A small volumetric Monte Carlo path tracer: the reference lbl's lattice is
// checked against. Two entry points:
//   slab():         plane-parallel slab, collimated normal incidence, analog
//                   photon walk; diffuse reflectance R, total and unscattered
//                   transmittance, each with its standard error.
//   render_image(): the image of a density grid lit by a collimated sun and an
//                   isotropic sky, seen through a render::Camera; delta
//                   (Woodcock) tracking, the medium's phase function sampled
//                   exactly (HG or the cloud's), next-event estimation
//                   towards the sun with ratio-tracking transmittance.
//
// Determinism: every work item (a block of photons, or one pixel's samples in
// one pass) draws from its own stream, seeded from (seed, item index), and the
// items' results are combined in a fixed order (photon counts are integers;
// pixels are independent). A result therefore depends on the seed and the
// sample count only, never on the number of threads.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/density_field.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/phase/phase_function.hpp"
#include "lbl/render/camera.hpp"
#include "lbl/render/image.hpp"
#include "lbl/render/renderer.hpp"
#include "lbl/scene/scene.hpp"

namespace lbl::reference {

// ---------------------------------------------------------------- random numbers

/// splitmix64: expands one 64-bit value into well-mixed seeds.
inline std::uint64_t splitmix64(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// xoshiro256**, one independent stream per (seed, stream index).
class Rng {
public:
    Rng(std::uint64_t seed, std::uint64_t stream) {
        // Mix the stream index through splitmix first so neighbouring streams
        // start from unrelated states.
        std::uint64_t m = seed;
        std::uint64_t st = splitmix64(m) ^ (stream * 0xD1B54A32D192ED03ull);
        for (auto& v : s_) v = splitmix64(st);
    }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    /// Uniform in [0, 1), 53 random bits.
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    /// Exponential free path of unit mean; 1 - u lies in (0, 1], so the log is finite.
    double exponential() { return -std::log(1.0 - uniform()); }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::array<std::uint64_t, 4> s_{};
};

// ---------------------------------------------------------------- phase sampling

/// Cosine of the scattering angle drawn from Henyey-Greenstein by inversion (phase/henyey_greenstein.hpp).
inline double sample_hg_cosine(double g, double u) { return phase::hg_sample_cosine(g, u); }

/// The unit direction at angle acos(cos_theta) from unit d, azimuth 2 pi u.
inline Eigen::Vector3d scatter_direction(const Eigen::Vector3d& d, double cos_theta, double u) {
    const double sin_theta = std::sqrt(std::max(0.0, 1 - cos_theta * cos_theta));
    const double phi = 2 * std::numbers::pi * u;
    // An orthonormal frame around d (Duff et al.'s branchless construction).
    const double sign = std::copysign(1.0, d.z());
    const double a = -1.0 / (sign + d.z());
    const double b = d.x() * d.y() * a;
    const Eigen::Vector3d t1(1 + sign * d.x() * d.x() * a, sign * b, -sign * d.x());
    const Eigen::Vector3d t2(b, sign + d.y() * d.y() * a, -d.y());
    return (cos_theta * d + sin_theta * (std::cos(phi) * t1 + std::sin(phi) * t2)).normalized();
}

// ---------------------------------------------------------------- budgets

/// A fixed number of samples, or, with time_budget_seconds > 0, batches of
/// `samples` (rounded up to whole blocks of 4096 photons) until the time is
/// spent, at least one batch.
struct Budget {
    long long samples = 100000;
    double time_budget_seconds = 0;
    std::uint64_t seed = 1;

    void validate() const {
        require_positive("samples", samples);
        require_in_range("time_budget_seconds", time_budget_seconds, Range{0.0, 1e9});
    }
};

namespace detail {
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace detail

// ---------------------------------------------------------------- slab

struct Estimate {
    double value = 0, standard_error = 0;
};

struct SlabResult {
    Estimate R;         ///< diffuse reflectance (every reflected photon scattered at least once)
    Estimate T;         ///< total transmittance
    Estimate T_direct;  ///< unscattered transmittance
    long long samples = 0;
    double seconds = 0;
};

struct SlabCounts {
    long long reflected = 0, transmitted = 0, direct = 0;
};

/// Photons [first, first + count) of the stream family `seed`, in blocks of a
/// fixed size, one stream per block; `first` lies on a block boundary.
inline SlabCounts slab_photons(double tau, double albedo, double g, std::uint64_t seed, long long first,
                               long long count) {
    constexpr long long block = 4096;
    const long long first_block = first / block, last_block = (first + count + block - 1) / block;
    long long reflected = 0, transmitted = 0, direct = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : reflected, transmitted, direct)
    for (long long b = first_block; b < last_block; ++b) {
        Rng rng(seed, static_cast<std::uint64_t>(b));
        const long long begin = std::max(first, b * block), end = std::min(first + count, (b + 1) * block);
        for (long long p = begin; p < end; ++p) {
            double z = 0, mu = 1;  // optical depth from the lit face; direction cosine along +z
            bool scattered = false;
            for (;;) {
                z += mu * rng.exponential();
                if (z < 0) {
                    ++reflected;
                    break;
                }
                if (z > tau) {
                    ++transmitted;
                    if (!scattered) ++direct;
                    break;
                }
                if (rng.uniform() >= albedo) break;  // absorbed
                scattered = true;
                const double c = sample_hg_cosine(g, rng.uniform());
                const double phi = 2 * std::numbers::pi * rng.uniform();
                const double s = std::sqrt(std::max(0.0, 1 - c * c));
                const double sm = std::sqrt(std::max(0.0, 1 - mu * mu));
                mu = std::clamp(mu * c + sm * s * std::cos(phi), -1.0, 1.0);
            }
        }
    }
    return {reflected, transmitted, direct};
}

/// Plane-parallel slab of optical thickness tau, collimated normal incidence.
inline SlabResult slab(double tau, double albedo, double g, const Budget& budget = {}) {
    require_in_range("tau", tau, Range{0.0, 1e6, Bound::open});
    require_in_range("albedo", albedo, Range{0.0, 1.0});
    require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    budget.validate();
    const auto t0 = std::chrono::steady_clock::now();
    // Batches start on block boundaries so each photon's stream is the same
    // whether it ran in the first batch or a later one.
    const long long batch = (budget.samples + 4095) / 4096 * 4096;
    SlabCounts total;
    long long n = 0;
    do {
        const long long count = budget.time_budget_seconds > 0 ? batch : budget.samples;
        const SlabCounts c = slab_photons(tau, albedo, g, budget.seed, n, count);
        total.reflected += c.reflected;
        total.transmitted += c.transmitted;
        total.direct += c.direct;
        n += count;
    } while (budget.time_budget_seconds > 0 && detail::seconds_since(t0) < budget.time_budget_seconds);
    auto binomial = [n](long long k) {
        const double p = double(k) / double(n);
        return Estimate{p, std::sqrt(p * (1 - p) / double(n))};
    };
    return {binomial(total.reflected), binomial(total.transmitted), binomial(total.direct), n,
            detail::seconds_since(t0)};
}

// ---------------------------------------------------------------- images

/// How the tracer reads the density between sites: constant over each cell (the lattice's meaning
/// of a site's density, one value for the whole site), or the renderer's trilinear field between
/// the sites' centres (clamped to the outermost centres inside the box), so that a picture of
/// lbl's is judged against the same medium it marches through.
enum class DensityInterpolation { cells, trilinear };

/// A density grid and its medium. Geometry as the renderer's: site (x, y, z)
/// is the cell [x, x + 1] x [y, y + 1] x [z, z + 1] in voxels, scaled by
/// voxel_size into world units; z is up. The density is piecewise constant per
/// cell unless `interpolation` says trilinear. The tracer takes the medium per
/// unit world length (Medium::per_length).
struct Volume {
    Extents extents{32, 32, 32};
    double voxel_size = 1;
    const DensityField<float>* density = nullptr;  ///< nullptr: density 1 in the whole box
    scene::Medium medium{0.9, 0.1, 0.0, scene::Model::physical};
    DensityInterpolation interpolation = DensityInterpolation::cells;

    void validate() const {
        extents.validate();
        require_in_range("voxel_size", voxel_size, Range{0.0, 1e30, Bound::open});
        medium.validate();
        if (density) {
            const Extents& d = density->extents();
            if (d.nx != extents.nx || d.ny != extents.ny || d.nz != extents.nz)
                throw std::invalid_argument("the density field's extents differ from the volume's");
        }
    }
};

struct Lighting {
    scene::Sun sun;
    double sky = 0;  ///< isotropic sky radiance, seen by rays that leave

    void validate() const {
        sun.validate();
        require_in_range("sky radiance", sky, Range{0.0, 1e30});
    }
};

/// An lbl scene's volume (referring to its density field, not copying it) and lighting, the sun's
/// direction made unit as the lattice makes it (Sun::unit_direction).
inline Volume volume_of(const scene::Scene& s) {
    return {s.extents, s.voxel_size, s.density ? &*s.density : nullptr, s.medium};
}
inline Lighting lighting_of(const scene::Scene& s) { return {{s.sun.unit_direction(), s.sun.intensity}, s.sky}; }

struct ImageResult {
    render::Image radiance;        ///< grey: the three channels are equal
    render::Image standard_error;  ///< per pixel, of the mean
    double mean_standard_error = 0;
    long long samples_per_pixel = 0;
    double seconds = 0;
    /// Paths cut short in the first pass, which ran past its time (ImageSettings): the image is
    /// biased dark where they ran, so a result with any is no reference.
    long long cut_paths = 0;
};

// ---------------------------------------------------------------- forward cone

/// A phase function with its scattering by less than a cone's half-angle
/// theta_c split off: p = W + N, W(mu) = p(mu) outside the cone and
/// min(p(mu), p(mu_c)) inside it, N = p - W >= 0 (only inside). N's share
/// 1 - k (k = <W>) is treated as no scattering at all, as delta-M treats a
/// forward peak: sigma_s -> k sigma_s, phase W / k. Exact but for deflections
/// below theta_c; the point is the next-event estimate, whose weight through a
/// diffraction peak (the cloud phase's HG 0.9946 reaches 68,000 times the mean)
/// is bounded by p(mu_c) instead. theta_c = 0 is the untouched phase (k = 1).
class ForwardCone {
public:
    ForwardCone(phase::PhaseFunction p, double half_angle_degrees)
        : p_(std::move(p)), mu_c_(std::cos(half_angle_degrees * std::numbers::pi / 180.0)), cap_(p_(mu_c_)) {
        require_in_range("forward cone half-angle (degrees)", half_angle_degrees, Range{0.0, 90.0});
        if (half_angle_degrees == 0) return;
        // <N> = (1/2) integral_{mu_c}^1 max(0, p - cap) dmu, in t = ln(1 - mu), where the peak's
        // width (1 - g)^2 is resolved: Simpson on [ln 1e-16, ln(1 - mu_c)].
        const double a = std::log(1e-16), b = std::log(1 - mu_c_);
        constexpr int n = 20000;  // even
        const double h = (b - a) / n;
        double s = 0;
        for (int i = 0; i <= n; ++i) {
            const double t = a + i * h, one_minus_mu = std::exp(t);
            const double f = std::max(0.0, p_(1 - one_minus_mu) - cap_) * one_minus_mu;
            s += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
        }
        kept_ = 1 - 0.5 * s * h / 3;
    }
    /// k: the share of the scattering that stays scattering.
    [[nodiscard]] double kept() const { return kept_; }
    /// W(mu) / (4 pi k): the probability density over solid angle of what stays.
    [[nodiscard]] double density(double mu) const {
        if (kept_ == 1) return p_.density(mu);
        return (mu > mu_c_ ? std::min(p_(mu), cap_) : p_(mu)) / (4 * std::numbers::pi * kept_);
    }
    /// A cosine drawn from W / k: from p, kept with probability W / p.
    template <class Uniform>
    [[nodiscard]] double sample_cosine(Uniform&& uniform) const {
        for (;;) {
            const double mu = p_.sample_cosine(uniform);
            if (kept_ == 1 || mu <= mu_c_) return mu;
            if (uniform() * p_(mu) <= cap_) return mu;
        }
    }

private:
    phase::PhaseFunction p_;
    double mu_c_, cap_, kept_ = 1;
};

namespace detail {

/// The time a pass of paths may take, shared by them: once one path sees it passed, every path
/// is cut at its next step (or before its first).
struct PassDeadline {
    std::chrono::steady_clock::time_point at;
    std::atomic<bool> passed{false};
};

/// A path's steps against its pass's deadline (none: the path runs to its end); a cut path keeps
/// its light so far, and `cut` says so.
struct PathClock {
    PassDeadline* deadline = nullptr;
    long long steps = 0;
    bool cut = false;
    explicit PathClock(PassDeadline* d = nullptr) : deadline(d), cut(d && d->passed.load(std::memory_order_relaxed)) {}
    /// One step; whether the path must end now. The clock is read every 1024 steps, the flag every 64.
    bool tick() {
        if (!deadline || cut || (++steps & 63) != 0) return cut;
        if (deadline->passed.load(std::memory_order_relaxed)) return cut = true;
        if ((steps & 1023) == 0 && std::chrono::steady_clock::now() >= deadline->at) {
            deadline->passed.store(true, std::memory_order_relaxed);
            cut = true;
        }
        return cut;
    }
};

struct Tracer {
    const Volume& v;
    Eigen::Vector3d sun;  // unit, the way light travels
    double irradiance, sky;
    double sigma_t, majorant;  // per voxel length (the tracer works in voxels)
    double albedo;
    ForwardCone phase;

    Tracer(const Volume& vol, const Lighting& l, double cone_degrees = 0)
        : Tracer(vol, l, vol.medium.per_length(vol.voxel_size), cone_degrees) {}
    Tracer(const Volume& vol, const Lighting& l, const PhysicalCoefficients& c, double cone_degrees)
        : v(vol),
          sun(l.sun.unit_vector()),
          irradiance(l.sun.intensity),
          sky(l.sky),
          sigma_t(c.cell_optical_thickness()),
          majorant(0),
          albedo(c.sigma_t() > 0 ? c.sigma_s / c.sigma_t() : 0),
          phase(vol.medium.phase_function(), cone_degrees) {
        // The cone's share 1 - k of the scattering leaves the extinction.
        const double removed = albedo * (1 - phase.kept());
        sigma_t *= 1 - removed;
        albedo = removed < 1 ? albedo * phase.kept() / (1 - removed) : 0;
        double max_density = 1;
        if (v.density) {
            const auto& d = v.density->values();
            max_density = d.empty() ? 0.0 : double(*std::max_element(d.begin(), d.end()));
        }
        majorant = sigma_t * max_density;
    }

    /// Entry and exit of the ray o + t d with the box (t0 > t1: a miss).
    [[nodiscard]] std::array<double, 2> span(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
        const double hi[3] = {double(v.extents.nx), double(v.extents.ny), double(v.extents.nz)};
        double t0 = 0, t1 = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
            if (d[a] == 0) {
                if (o[a] < 0 || o[a] > hi[a]) return {1, 0};
                continue;
            }
            double ta = (0 - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
            if (ta > tb) std::swap(ta, tb);
            t0 = std::max(t0, ta);
            t1 = std::min(t1, tb);
        }
        return {t0, t1};
    }

    /// Extinction per voxel length at p (in voxels), piecewise constant per cell.
    [[nodiscard]] double extinction(const Eigen::Vector3d& p) const {
        if (!v.density) return sigma_t;
        if (v.interpolation == DensityInterpolation::trilinear)
            return sigma_t * TrilinearStencil(v.extents, p)(v.density->data());
        const auto clamp_axis = [](double u, long long n) {
            return std::clamp(static_cast<long long>(std::floor(u)), 0LL, n - 1);
        };
        const long long x = clamp_axis(p.x(), v.extents.nx), y = clamp_axis(p.y(), v.extents.ny),
                        z = clamp_axis(p.z(), v.extents.nz);
        return sigma_t * double((*v.density)[v.extents.site(x, y, z)]);
    }

    /// Ratio tracking: transmittance from p to the box's edge along d.
    [[nodiscard]] double transmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& d, Rng& rng,
                                       PathClock& clock) const {
        if (majorant <= 0) return 1;
        const auto [t0, t1] = span(p, d);
        double t = std::max(t0, 0.0), tr = 1;
        for (;;) {
            t += rng.exponential() / majorant;
            if (t >= t1) return tr;
            tr *= 1 - extinction(p + t * d) / majorant;
            if (tr <= 0) return 0;
            if (clock.tick()) return tr;
        }
    }

    /// One path from the camera (origin and unit direction in voxels): radiance.
    [[nodiscard]] double radiance(Eigen::Vector3d o, Eigen::Vector3d d, Rng& rng) const {
        PathClock unbounded;
        return radiance(o, d, rng, unbounded);
    }
    /// The same, cut where `clock` says (its light so far).
    [[nodiscard]] double radiance(Eigen::Vector3d o, Eigen::Vector3d d, Rng& rng, PathClock& clock) const {
        double L = 0;
        for (;;) {
            const auto [t0, t1] = span(o, d);
            if (t0 > t1 || majorant <= 0) return L + sky;
            // Delta tracking inside the box: tentative collisions at the
            // majorant's rate, real with probability sigma_t(x) / majorant.
            double t = t0;
            bool collided = false;
            while (true) {
                t += rng.exponential() / majorant;
                if (t >= t1) break;
                if (rng.uniform() * majorant < extinction(o + t * d)) {
                    collided = true;
                    break;
                }
                if (clock.tick()) return L;
            }
            if (!collided) return L + sky;
            const Eigen::Vector3d x = o + t * d;
            // Next-event estimation towards the sun: light travelling along
            // `sun` scatters into -d, the way back to the camera.
            const double cos_sun = sun.dot(-d);
            L += albedo * irradiance * phase.density(cos_sun) * transmittance(x, -sun, rng, clock);
            if (clock.tick()) return L;
            // Analog absorption: the path goes on with probability albedo, which
            // the next events' factor albedo already accounts for on average.
            if (rng.uniform() >= albedo) return L;
            const double c = phase.sample_cosine([&] { return rng.uniform(); });
            d = scatter_direction(d, c, rng.uniform());
            o = x;
        }
    }
};

}  // namespace detail

struct ImageSettings {
    /// Per pass; with a time budget, passes run until it is spent. Every pixel takes the first
    /// pass; its paths are cut (ImageResult::cut_paths) where it runs past twice the budget (at
    /// least the budget and a second): in a thick medium a path can take longer than any budget.
    long long samples_per_pixel = 16;
    double time_budget_seconds = 0;
    std::uint64_t seed = 1;
    /// Deflections below this half-angle count as none (ForwardCone); 0: the phase as it is.
    double forward_cone_degrees = 0;
    /// Every path through its pixel's centre, as the renderer's one ray per pixel, instead of
    /// spread over the pixel (which averages detail the pixel's centre does not see).
    bool pixel_centres = false;

    void validate() const {
        require_positive("samples_per_pixel", samples_per_pixel);
        require_in_range("time_budget_seconds", time_budget_seconds, Range{0.0, 1e9});
        require_in_range("forward cone half-angle (degrees)", forward_cone_degrees, Range{0.0, 90.0});
    }
};

/// The image of `volume` lit by `lighting` through `camera` (world units; the
/// box spans [0, n * voxel_size] per axis).
inline ImageResult render_image(const Volume& volume, const Lighting& lighting, const render::Camera& camera,
                                const ImageSettings& settings = {}) {
    volume.validate();
    lighting.validate();
    camera.validate();
    settings.validate();
    const auto t0 = std::chrono::steady_clock::now();
    const detail::Tracer tracer(volume, lighting, settings.forward_cone_degrees);
    const std::size_t pixels = std::size_t(camera.width) * std::size_t(camera.height);
    std::vector<double> sum(pixels, 0.0), sum2(pixels, 0.0);
    long long n = 0;
    long long pass = 0, cut = 0;
    detail::PassDeadline first_pass;
    first_pass.at = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(
                             settings.time_budget_seconds + std::max(settings.time_budget_seconds, 1.0)));
    detail::PassDeadline* deadline = settings.time_budget_seconds > 0 ? &first_pass : nullptr;
    do {
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : cut)
        for (long long i = 0; i < static_cast<long long>(pixels); ++i) {
            Rng rng(settings.seed, static_cast<std::uint64_t>(pass) * pixels + static_cast<std::uint64_t>(i));
            const long long row = i / camera.width, column = i % camera.width;
            double s = 0, s2 = 0;
            for (long long k = 0; k < settings.samples_per_pixel; ++k) {
                const double px = double(column) + (settings.pixel_centres ? 0.5 : rng.uniform());
                const double py = double(row) + (settings.pixel_centres ? 0.5 : rng.uniform());
                const render::Ray ray = camera.ray(px, py);
                detail::PathClock clock{deadline};
                const double L = tracer.radiance(ray.origin / volume.voxel_size, ray.direction, rng, clock);
                cut += clock.cut ? 1 : 0;
                s += L;
                s2 += L * L;
            }
            sum[std::size_t(i)] += s;
            sum2[std::size_t(i)] += s2;
        }
        n += settings.samples_per_pixel;
        ++pass;
        deadline = nullptr;  // a later pass starts only while the budget lasts, and ends as the first did
    } while (settings.time_budget_seconds > 0 && cut == 0 && detail::seconds_since(t0) < settings.time_budget_seconds);

    ImageResult r{render::Image::blank(camera.width, camera.height),
                  render::Image::blank(camera.width, camera.height),
                  0,
                  n,
                  0,
                  cut};
    double se_sum = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
        const double mean = sum[i] / double(n);
        const double var = n > 1 ? std::max(0.0, (sum2[i] - double(n) * mean * mean) / double(n - 1)) : 0.0;
        const double se = std::sqrt(var / double(n));
        se_sum += se;
        for (int c = 0; c < 3; ++c) {
            r.radiance.rgb[i * 3 + std::size_t(c)] = float(mean);
            r.standard_error.rgb[i * 3 + std::size_t(c)] = float(se);
        }
    }
    r.mean_standard_error = se_sum / double(pixels);
    r.seconds = detail::seconds_since(t0);
    return r;
}

}  // namespace lbl::reference
