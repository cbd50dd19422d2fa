#pragma once
// Iterating a lattice to its steady state.
//
// Residual: the relative L1 change of the site density per step, measured over
// the last `check_interval` steps k,
//   r_t = sum_x |rho_t(x) - rho_{t-k}(x)| / (k sum_x rho_t(x)).
// Near steady state the error decays geometrically, e_t ~ a^t, and so does r;
// the rate a, estimated from consecutive residuals, turns the residual into an
// estimate of the remaining relative L1 error, e_t = r k a^k / (1 - a^k) (the
// changes still to come, summed), and the steps still needed into an ETA. The run stops when r falls
// below the tolerance or at the step limit.
//
// Stochastically rounded storage (half, core/half.hpp) leaves a noise N in every snapshot of the
// field, so r has a floor near N / k that a small tolerance may lie below. When r stops falling
// there, the interval k is doubled once: if the change over the interval, r k, stays about the same
// (noise) rather than doubling (a slow signal), the field has reached its fixed point to within its
// noise, and the run stops there, converged, with N = r k reported. At every check the run-time guard (analysis/guard.hpp)
// stops a run whose densities turn non-finite or whose total grows beyond the inflow.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/analysis/guard.hpp"
#include "lbl/core/progress.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::scene {

/// Something that advances a lattice and reports its site densities (CPU or GL).
template <class S>
concept SteppingLattice = requires(S& s, long long n, std::vector<float>& rho) {
    s.advance(n);
    s.density(rho);
    { s.sites() } -> std::convertible_to<std::size_t>;
};

struct SteadyStateSettings {
    double tolerance = 1e-5;        ///< residual to stop at
    long long max_steps = 20000;    ///< step limit
    int check_interval = 10;        ///< steps between residual checks (even: in-place lattices)
    long long min_steps = 0;        ///< at least this many (e.g. the lattice's crossing time)
    int progress = -1;              ///< progress bar: -1 when stderr is a terminal, 0 off, 1 on
    analysis::GuardSettings guard;  ///< the run-time guard's inflow per step and round-off allowance

    void validate() const {
        require_in_range("tolerance", tolerance, Range{0.0, 1.0, Bound::open, Bound::open});
        require_positive("max_steps", max_steps);
        require_positive("check_interval", check_interval);
        require_in_range("min_steps", double(min_steps), Range{0.0, double(max_steps)});
    }
};

struct ResidualSample {
    long long step;
    double residual;
    double seconds;
};

struct SteadyStateReport {
    long long steps = 0;
    double residual = std::numeric_limits<double>::quiet_NaN();
    double rate = std::numeric_limits<double>::quiet_NaN();             ///< estimated error decay per step
    double estimated_error = std::numeric_limits<double>::quiet_NaN();  ///< relative L1, to steady state
    bool converged = false;
    /// Relative L1 noise of the field where the run stopped at it (stochastically rounded storage).
    double noise_floor = std::numeric_limits<double>::quiet_NaN();
    double seconds = 0.0;
    std::vector<ResidualSample> history;  ///< by step, or by sweep for the sweep solver
    /// The sweep solver's (scene/sweep_solver.hpp): its iterations, each a step and a sweep, and
    /// site updates, steps and sweeps counted alike; why it stopped short, if it did.
    long long sweeps = 0;
    long long site_updates = 0;
    double coarse_seconds = 0.0;  ///< of `seconds`, in the coarse balance's solves
    int coarse_cells = 0;         ///< the coarse balance's cell edge in sites (0: none)
    int unbalanced = 0;           ///< sweeps whose coarse balance could not be solved (left as they were)
    std::string stopped_because;
};

/// The sums of the relative change: sum |now - before| and sum |now|.
inline std::array<double, 2> change_sums(const std::vector<float>& now, const std::vector<float>& before) {
    double diff = 0.0, total = 0.0;
    const long long n = static_cast<long long>(now.size());
#pragma omp parallel for reduction(+ : diff, total) schedule(static)
    for (long long s = 0; s < n; ++s) {
        diff += std::abs(double(now[std::size_t(s)]) - double(before[std::size_t(s)]));
        total += std::abs(double(now[std::size_t(s)]));
    }
    return {diff, total};
}
/// Relative L1 change per step, from those sums over fields `steps` apart.
inline double relative_change(const std::array<double, 2>& sums, long long steps) {
    const auto [diff, total] = sums;
    if (total == 0.0) return diff == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    return diff / (total * double(steps));
}
inline double relative_change(const std::vector<float>& now, const std::vector<float>& before, long long steps) {
    return relative_change(change_sums(now, before), steps);
}

/// A stepper whose lattice is split over ranks (lbl/mpi) sums its parts' values over them.
template <class S>
concept DistributedStepper = requires(const S& s, std::span<double> values) {
    s.sum_over_ranks(values);
    { s.origin() } -> std::convertible_to<std::array<long long, 3>>;
};

/// Whether a stepper's stored populations carry rounding noise (stochastically rounded half).
template <SteppingLattice S>
bool rounds_stochastically(const S& stepper) {
    if constexpr (requires {
                      { stepper.rounds_stochastically() } -> std::convertible_to<bool>;
                  })
        return stepper.rounds_stochastically();
    else return false;
}

/// The stepper's extents where it has them; otherwise its sites as one row (the guard names site indices).
template <SteppingLattice S>
Extents stepper_extents(const S& stepper) {
    if constexpr (requires {
                      { stepper.extents() } -> std::convertible_to<Extents>;
                  })
        return stepper.extents();
    else return Extents{static_cast<long long>(stepper.sites()), 1, 1};
}

template <SteppingLattice S>
SteadyStateReport iterate_to_steady_state(S& stepper, const SteadyStateSettings& settings,
                                          const std::string& label = "steady state") {
    settings.validate();
    SteadyStateReport report;
    ProgressBar bar(stderr, settings.progress);
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };

    std::vector<float> before, now;
    stepper.density(before);
    analysis::RunGuard guard(stepper_extents(stepper), settings.guard);
    if constexpr (DistributedStepper<S>)
        guard.distribute([&](std::span<double> v) { stepper.sum_over_ranks(v); }, stepper.origin());
    guard.check(before, 0);
    double previous = std::numeric_limits<double>::quiet_NaN();
    const bool noisy = rounds_stochastically(stepper);
    // A snapshot's noise adds about N / k to the residual (N ~ 5e-5 in a cloud): four times the
    // interval keeps it well below a tolerance of 1e-5.
    long long interval = noisy ? 4 * settings.check_interval : settings.check_interval;
    double change_before_doubling = std::numeric_limits<double>::quiet_NaN();  // r k, when k was doubled
    while (report.steps < settings.max_steps) {
        const long long k = std::min<long long>(interval, settings.max_steps - report.steps);
        stepper.advance(k);
        report.steps += k;
        stepper.density(now);
        guard.check(now, report.steps);
        auto sums = change_sums(now, before);
        if constexpr (DistributedStepper<S>) stepper.sum_over_ranks(sums);
        report.residual = relative_change(sums, k);
        report.history.push_back({report.steps, report.residual, elapsed()});
        // Rate per step from two residuals k apart; only meaningful while they fall (with noisy
        // storage, while they fall by more than its noise makes them waver: 10%).
        if (previous > 0.0 && report.residual > 0.0 && report.residual < (noisy ? 0.9 : 1.0) * previous) {
            report.rate = std::pow(report.residual / previous, 1.0 / double(k));
            const double ak = std::pow(report.rate, double(k));
            report.estimated_error = report.residual * double(k) * ak / (1.0 - ak);
        }
        // A field that did not change over k steps repeats them: steady (a scene without light).
        if (report.residual == 0.0) report.estimated_error = 0.0;
        const double falling_from = previous;
        previous = report.residual;
        std::swap(before, now);
        if (report.residual <= settings.tolerance && report.steps >= settings.min_steps) {
            report.converged = true;
            break;
        }
        if (noisy && report.steps >= settings.min_steps) {
            const double change = report.residual * double(k);
            if (std::isfinite(change_before_doubling)) {  // the first residual after doubling k
                if (change < 1.5 * change_before_doubling) {
                    report.noise_floor = change;
                    report.estimated_error = std::max(report.estimated_error, change);
                    report.converged = true;
                    break;
                }
                change_before_doubling = std::numeric_limits<double>::quiet_NaN();
            } else if (report.residual >= falling_from && interval < 64 * settings.check_interval) {
                change_before_doubling = change;
                interval *= 2;
                previous = std::numeric_limits<double>::quiet_NaN();  // no rate across the two intervals
            }
        }
        if (bar.enabled()) {
            double remaining = std::numeric_limits<double>::quiet_NaN();
            if (report.rate > 0.0 && report.rate < 1.0)
                remaining = std::max(0.0, std::log(settings.tolerance / report.residual) / std::log(report.rate));
            const double per_step = elapsed() / double(report.steps);
            const double fraction = std::isfinite(remaining) ? report.steps / (report.steps + remaining) : NAN;
            char text[160];
            std::snprintf(text, sizeof text, "%s: step %lld, residual %.2e (to %.0e), ETA %s", label.c_str(),
                          report.steps, report.residual, settings.tolerance,
                          format_duration(remaining * per_step).c_str());
            bar.update(fraction, text);
        }
    }
    bar.finish();
    report.seconds = elapsed();
    std::array<double, 1> sites{double(stepper.sites())};
    if constexpr (DistributedStepper<S>) stepper.sum_over_ranks(sites);
    report.site_updates = report.steps * static_cast<long long>(sites[0]);
    return report;
}

}  // namespace lbl::scene
