#pragma once
// A phase function chosen at run time, for what handles every phase alike: the
// renderer's single scattering, the Monte Carlo reference's sampling, and the
// forward-peak truncation (scene/truncation.hpp), which needs its Legendre
// moments chi_l = (1/2) integral p(mu) P_l(mu) dmu (chi_0 = 1, chi_1 = the mean cosine).
// The lattice's collisions take their phase as a type (HenyeyGreenstein, Isotropic).
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include "lbl/core/validate.hpp"
#include "lbl/phase/cloud.hpp"
#include "lbl/phase/henyey_greenstein.hpp"

namespace lbl::phase {

enum class PhaseKind { henyey_greenstein, cloud };

/// "hg" or "cloud" (the tools' --phase) as a PhaseKind.
inline PhaseKind parse_phase_kind(std::string_view name) {
    if (name == "hg") return PhaseKind::henyey_greenstein;
    if (name == "cloud") return PhaseKind::cloud;
    throw std::invalid_argument("phase " + std::string(name) + ": expected hg or cloud");
}

/// <P_l> under HG(g) is g^l; <mu^2 P_l> follows from mu P_l = ((l + 1) P_(l+1) + l P_(l-1)) / (2 l + 1).
inline double hg_moment_mu2(double g, int l) {
    const auto a = [](int k) { return double(k + 1) / double(2 * k + 1); };
    const auto b = [](int k) { return double(k) / double(2 * k + 1); };
    double m = a(l) * a(l + 1) * std::pow(g, l + 2) + a(l) * b(l + 1) * std::pow(g, l);
    if (l >= 1) m += b(l) * a(l - 1) * std::pow(g, l);
    if (l >= 2) m += b(l) * b(l - 1) * std::pow(g, l - 2);
    return m;
}

class PhaseFunction {
public:
    /// Isotropic: HG at g = 0.
    PhaseFunction() : phase_(HenyeyGreenstein(0.0)) {}
    static PhaseFunction henyey_greenstein(double g) { return PhaseFunction(HenyeyGreenstein(g)); }
    static PhaseFunction cloud(double droplet_diameter) { return PhaseFunction(CloudPhase(droplet_diameter)); }

    [[nodiscard]] PhaseKind kind() const {
        return std::holds_alternative<CloudPhase>(phase_) ? PhaseKind::cloud : PhaseKind::henyey_greenstein;
    }
    /// p(mu), mean 1 over the sphere.
    [[nodiscard]] double operator()(double mu) const {
        return std::visit([mu](const auto& p) { return p(mu); }, phase_);
    }
    /// p(mu) / (4 pi): the probability density over solid angle.
    [[nodiscard]] double density(double mu) const {
        if (const auto* hg = std::get_if<HenyeyGreenstein>(&phase_)) {
            return hg_stable(hg->g(), mu) / (4 * std::numbers::pi);
        }
        return (*this)(mu) / (4.0 * std::numbers::pi);
    }
    [[nodiscard]] double mean_cosine() const {
        return std::visit([](const auto& p) { return p.mean_cosine(); }, phase_);
    }
    /// chi_l, exact (closed forms from HG's moments g^l).
    [[nodiscard]] double legendre_moment(int l) const {
        if (const auto* hg = std::get_if<HenyeyGreenstein>(&phase_)) return std::pow(hg->g(), l);
        const auto& c = std::get<CloudPhase>(phase_);
        const Draine& d = c.draine();
        const double gd = d.g();
        const double draine = (std::pow(gd, l) + d.alpha() * hg_moment_mu2(gd, l)) /
                              (1.0 + d.alpha() * (1.0 + 2.0 * gd * gd) / 3.0);
        return (1.0 - c.draine_weight()) * std::pow(c.peak().g(), l) + c.draine_weight() * draine;
    }
    /// A cosine drawn exactly from p; `uniform()` returns numbers uniform in [0, 1).
    template <class Uniform>
    [[nodiscard]] double sample_cosine(Uniform&& uniform) const {
        return std::visit([&](const auto& p) { return p.sample_cosine(uniform); }, phase_);
    }

private:
    template <class P>
    explicit PhaseFunction(P p) : phase_(p) {}
    std::variant<HenyeyGreenstein, CloudPhase> phase_;
};

}  // namespace lbl::phase
