#pragma once
// Von Neumann analysis of a collision with uniform parameters. A Fourier mode
// exp(i k.x) of the populations is multiplied each step by
//   G(k) = diag_j(exp(-i k.c_j)) Lambda_rho,   Lambda_rho = I + rho (Lambda - I),
// (the gather form streams f_j from x - c_j). The scheme is stable when no
// eigenvalue of any G(k) leaves the unit circle; it is stable but oscillating
// when a mode with a negative real eigenvalue decays slowly (sigma_t near 2,
// rho near 0 on D1Q2): the field alternates in sign from step to step before it
// settles. Negative entries of Lambda_rho (sigma_t > 1 + sigma_s w_i, or a
// density above 1) mean a positive state can turn negative, even when stable.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <concepts>
#include <numbers>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "lbl/collision/collision.hpp"
#include "lbl/core/eigen.hpp"

namespace lbl::analysis {

enum class Verdict { stable, oscillating, unstable };

inline const char* to_string(Verdict v) {
    switch (v) {
        case Verdict::stable: return "stable";
        case Verdict::oscillating: return "stable but oscillating";
        case Verdict::unstable: return "unstable";
    }
    return "?";
}

/// One word per verdict, for machine-readable output: stable, oscillating, unstable.
inline const char* key(Verdict v) { return v == Verdict::oscillating ? "oscillating" : to_string(v); }

struct StabilityReport {
    double spectral_radius = 0.0;     ///< max over k of the largest |eigenvalue| of G(k)
    std::array<double, 3> worst_k{};  ///< the wave vector where it is reached
    double oscillation = 0.0;         ///< largest |lambda| of Lambda_rho's negative real eigenvalues
    double min_entry = 0.0;           ///< smallest entry of Lambda_rho
    /// Largest |eigenvalue| of Lambda_rho besides its slowest mode (the conserved 1 of a photon-
    /// conserving Lambda): the rate at which the direction distribution settles, sign flips or not.
    double transient = 0.0;
    Verdict verdict = Verdict::stable;
    std::string reason;
};

/// Modes alternating in sign that decay by less than this per step are reported as oscillating
/// (after 10 steps such a mode still holds 0.5^10 = 1e-3 of its amplitude).
inline constexpr double oscillation_threshold = 0.5;

/// G(k) over a grid of `samples` wave numbers per lattice axis in [0, 2 pi), for an update matrix
/// `lambda` (Lambda_rho) of a d-dimensional lattice with `velocities` (d components used). A
/// template only so that a file instantiates Eigen's eigensolvers when it calls it: they are
/// slow to compile (a KernelTable carries one instantiation, see scene/kernel.hpp).
template <class Matrix = Eigen::MatrixXd>
requires std::same_as<Matrix, Eigen::MatrixXd> StabilityReport
von_neumann_matrix(const Matrix& lambda, std::span<const std::array<int, 3>> velocities, int d, int samples = 12) {
    using Complex = std::complex<double>;
    const int q = static_cast<int>(lambda.rows());
    if (lambda.cols() != q || static_cast<int>(velocities.size()) != q)
        throw std::invalid_argument("von_neumann: the update matrix and the velocities disagree in size");
    StabilityReport r;
    r.min_entry = lambda.minCoeff();
    const int n1 = samples, n2 = d > 1 ? samples : 1, n3 = d > 2 ? samples : 1;
    // G(k) = S + iT is analysed through its real form [[S, -T], [T, S]], whose eigenvalues are
    // those of G and their conjugates: the same spectral radius, with one (real) eigensolver.
    Eigen::MatrixXd g(2 * q, 2 * q);
    for (int a = 0; a < n1; ++a)
        for (int b = 0; b < n2; ++b)
            for (int c = 0; c < n3; ++c) {
                const std::array<double, 3> k{2 * std::numbers::pi * a / n1, 2 * std::numbers::pi * b / n2,
                                              2 * std::numbers::pi * c / n3};
                for (int i = 0; i < q; ++i) {
                    double phase = 0.0;
                    for (int axis = 0; axis < d; ++axis) phase += k[axis] * velocities[std::size_t(i)][axis];
                    const Complex shift = std::polar(1.0, -phase);
                    for (int j = 0; j < q; ++j) {
                        const Complex v = shift * lambda(i, j);
                        g(i, j) = g(q + i, q + j) = v.real();
                        g(q + i, j) = v.imag();
                        g(i, q + j) = -v.imag();
                    }
                }
                for (const Complex& ev : eigenvalues(g)) {
                    const double m = std::abs(ev);
                    if (m > r.spectral_radius) {
                        r.spectral_radius = m;
                        r.worst_k = k;
                    }
                }
            }
    // Oscillation is a property of the local update (k = 0): a negative real eigenvalue of
    // Lambda_rho flips the sign of its mode each step. (At other k, streaming alone has
    // eigenvalues of -1: a pattern carried along, not a stiff mode.)
    const Eigen::VectorXcd local = eigenvalues(lambda);
    for (const auto& ev : local)
        if (ev.real() < 0 && std::abs(ev.imag()) < 1e-9) r.oscillation = std::max(r.oscillation, std::abs(ev));
    Eigen::Index slowest = 0;
    for (Eigen::Index i = 1; i < local.size(); ++i)
        if (local(i).real() > local(slowest).real()) slowest = i;
    for (Eigen::Index i = 0; i < local.size(); ++i)
        if (i != slowest) r.transient = std::max(r.transient, std::abs(local(i)));
    std::ostringstream why;
    if (r.spectral_radius > 1.0 + 1e-9) {
        r.verdict = Verdict::unstable;
        why << "the mode k = (" << r.worst_k[0] << ", " << r.worst_k[1] << ", " << r.worst_k[2] << ") grows by "
            << r.spectral_radius << " per step";
    } else if (r.oscillation > oscillation_threshold) {
        r.verdict = Verdict::oscillating;
        why << "a mode alternates in sign each step, decaying only by a factor " << r.oscillation << " per step";
    } else {
        why << "every mode decays or is conserved (spectral radius " << r.spectral_radius << ")";
    }
    if (r.min_entry < 0)
        why << "; Lambda has a negative entry (" << r.min_entry << "), so populations can turn negative";
    r.reason = why.str();
    return r;
}

/// The same for a collision at a uniform medium density.
template <Collision C>
StabilityReport von_neumann(const C& collision, double density = 1.0, int samples = 12) {
    using D = typename C::descriptor;
    return von_neumann_matrix(Eigen::MatrixXd(lambda_at_density(collision, density)), velocities3<D>, D::d, samples);
}

/// Steps a mode decaying by `factor` per step needs to fall to 1e-3 of its amplitude (-1 when it
/// does not decay, as a factor that rounds to 1).
inline long long steps_to_decay(double factor) {
    if (!(factor < 1.0)) return -1;
    if (factor <= 0.0) return 1;
    return static_cast<long long>(std::ceil(std::log(1e-3) / std::log(factor)));
}

/// For a stable but oscillating report, the warning a run prints: what oscillates and how fast it
/// decays. Empty for stable settings.
inline std::string stability_warning(const StabilityReport& r, const std::string& parameters) {
    if (r.verdict != Verdict::oscillating) return {};
    std::ostringstream s;
    s << parameters << ": stable but oscillating: a mode alternates in sign each step and decays only by a factor "
      << r.oscillation << " per step (";
    if (const long long steps = steps_to_decay(r.oscillation); steps > 0) s << steps << " steps to fall to 1e-3)";
    else s << "it does not decay in double precision)";
    if (r.min_entry < 0) s << "; populations can turn negative";
    return s.str();
}

/// Parameter validation: refuses settings the analysis finds unstable, naming the parameters and the
/// reason, and returns the report (stability_warning() tells about oscillating ones). `max_density`
/// is the largest medium density the run will see (Lambda_rho moves from I towards Lambda as it
/// grows). `samples` wave numbers per axis; an even count puts k = 0 and k = pi on the grid.
inline StabilityReport require_stable(const StabilityReport& r, const std::string& parameters) {
    if (r.verdict == Verdict::unstable) throw std::invalid_argument(parameters + ": unstable: " + r.reason);
    return r;
}

template <Collision C>
StabilityReport require_stable(const C& collision, const std::string& parameters, double max_density = 1.0,
                               int samples = 8) {
    return require_stable(von_neumann(collision, max_density, samples), parameters);
}

}  // namespace lbl::analysis
