#pragma once
// A run-time guard: stops a run that has gone wrong, with the step and the site.
//
// Given the site densities after some step it refuses
//   - a non-finite density (NaN or Inf), naming the first such site;
//   - growth of the total photon count beyond what enters through open faces
//     plus round-off: every collision lbl ships conserves photons (the columns
//     of Lambda sum to 1), so the total can only rise by the inflow.
// Checks read densities any backend gives, so the same guard serves CPU and GL.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/descriptor/descriptor.hpp"

namespace lbl::analysis {

/// A run stopped by the guard: what went wrong, after which step, at which site.
class NumericalFailure : public std::runtime_error {
public:
    NumericalFailure(const std::string& what, long long step, std::array<long long, 3> site)
        : std::runtime_error(what), step_(step), site_(site) {}
    [[nodiscard]] long long step() const { return step_; }
    [[nodiscard]] const std::array<long long, 3>& site() const { return site_; }

private:
    long long step_;
    std::array<long long, 3> site_;
};

/// Photons entering per step through the open faces: inflow_i times the sites whose upstream
/// neighbour r - c_i lies outside an open face.
/// The same for a lattice given by its velocities (three components each, 0 past its dimension).
template <class Inflow>
double inflow_per_step(const Extents& e, const Boundaries& b, std::span<const std::array<int, 3>> velocities,
                       const Inflow& inflow) {
    double total = 0.0;
    for (std::size_t i = 0; i < velocities.size(); ++i) {
        double inside = 1.0;  // sites whose upstream neighbour is inside (or wrapped)
        for (int a = 0; a < 3; ++a) {
            const long long c = std::abs(velocities[i][a]);
            inside *= double(b.is_periodic(a) ? e[a] : std::max<long long>(0, e[a] - c));
        }
        total += double(inflow[i]) * (double(e.sites()) - inside);
    }
    return total;
}

template <Descriptor D, class Inflow>
double inflow_per_step(const Extents& e, const Boundaries& b, const Inflow& inflow) {
    return inflow_per_step(e, b, std::span<const std::array<int, 3>>(velocities3<D>), inflow);
}

struct GuardSettings {
    /// Photons entering per step: 0 on a closed lattice, inflow_per_step() on an open one; the
    /// default, infinity, leaves growth unchecked (non-finite values are always refused).
    double inflow_per_step = infinity;
    /// Relative growth of the total allowed per step, and once per check, for round-off:
    /// far above float's (about 1e-12 per step with the compensated rest balance).
    double round_off_per_step = 1e-7;
    double round_off_per_check = 1e-6;
};

class RunGuard {
public:
    explicit RunGuard(Extents extents, GuardSettings settings = {}) : extents_(extents), settings_(settings) {
        require_in_range("inflow per step", settings.inflow_per_step, Range{0.0, infinity});
    }

    /// Sums over every part of a lattice split over ranks (lbl/mpi), each rank's guard seeing its
    /// part, whose site 0 is at `origin` of the whole: the guard then judges the whole lattice's
    /// total, and every rank ends where one part holds a non-finite value.
    using Reduce = std::function<void(std::span<double>)>;
    void distribute(Reduce sum_over_ranks, std::array<long long, 3> origin) {
        reduce_ = std::move(sum_over_ranks);
        origin_ = origin;
    }

    /// Checks the site densities (site order, x fastest) after `step` steps; throws NumericalFailure.
    template <class T>
    void check(const std::vector<T>& density, long long step) {
        if (density.size() != extents_.sites()) {
            std::ostringstream m;
            m << "the guard got " << density.size() << " densities for " << extents_.sites() << " sites";
            throw std::invalid_argument(m.str());
        }
        double total = 0.0, largest = -1.0;
        std::size_t bad = density.size(), count_bad = 0, at_largest = 0;
        for (std::size_t s = 0; s < density.size(); ++s) {
            const double u = static_cast<double>(density[s]);
            if (!std::isfinite(u)) {
                if (count_bad++ == 0) bad = s;
                continue;
            }
            total += u;
            if (std::abs(u) > largest) largest = std::abs(u), at_largest = s;
        }
        if (reduce_) {
            std::array<double, 2> whole{double(count_bad), total};
            reduce_(whole);
            total = whole[1];
            if (whole[0] > 0.0 && count_bad == 0) {
                std::ostringstream m;
                m << "the run diverged: after step " << step << " " << whole[0]
                  << " sites of another rank's part are non-finite";
                throw NumericalFailure(m.str(), step, {0, 0, 0});
            }
        }
        if (count_bad > 0) {
            std::ostringstream m;
            m << "the run diverged: after step " << step << " site " << site_text(bad) << " holds "
              << format_value(static_cast<double>(density[bad])) << " (the first of " << count_bad
              << " non-finite sites)";
            if (checked_) m << "; the last check, after step " << last_step_ << ", was finite";
            throw NumericalFailure(m.str(), step, coordinates(bad));
        }
        if (checked_ && step > last_step_) {
            const double steps = double(step - last_step_);
            // One step more than ran: in place (the AA pattern) a lattice after an odd step count
            // already holds the next step's inflow at its open faces.
            const double inflow = settings_.inflow_per_step * (steps + 1);
            const double scale = std::max(std::abs(last_total_) + inflow, 1e-300);
            const double allowed = inflow +
                                   scale * (settings_.round_off_per_check + settings_.round_off_per_step * steps);
            if (std::isfinite(allowed) && total - last_total_ > allowed) {
                std::ostringstream m;
                m << "the run is unstable: between steps " << last_step_ << " and " << step
                  << " the total photon count grew from " << last_total_ << " to " << total << ", more than the "
                  << settings_.inflow_per_step << " photons per step that enter and round-off allow; the largest "
                  << "density, " << largest << ", is at site " << site_text(at_largest);
                throw NumericalFailure(m.str(), step, coordinates(at_largest));
            }
        }
        checked_ = true;
        last_step_ = step;
        last_total_ = total;
    }

    [[nodiscard]] double last_total() const { return last_total_; }

private:
    [[nodiscard]] std::array<long long, 3> coordinates(std::size_t s) const {
        const auto site = static_cast<long long>(s);
        return {origin_[0] + site % extents_.nx, origin_[1] + site / extents_.nx % extents_.ny,
                origin_[2] + site / (extents_.nx * extents_.ny)};
    }
    [[nodiscard]] std::string site_text(std::size_t s) const {
        const auto c = coordinates(s);
        std::ostringstream text;  // not "(" + std::string: GCC 12 warns falsely (-Wrestrict) on that
        text << '(' << c[0] << ", " << c[1] << ", " << c[2] << ')';
        return text.str();
    }

    Extents extents_;
    GuardSettings settings_;
    bool checked_ = false;
    long long last_step_ = 0;
    double last_total_ = 0.0;
    Reduce reduce_;
    std::array<long long, 3> origin_{0, 0, 0};
};

}  // namespace lbl::analysis
