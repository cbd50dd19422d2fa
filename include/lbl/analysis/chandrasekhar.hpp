#pragma once
// Chandrasekhar's H-function for isotropic scattering with single-scattering
// albedo a, and the exact reflectances of a semi-infinite medium built on it.
//
// H solves the nonlinear integral equation in its alternative form
//   1 / H(mu) = sqrt(1 - a) + (a / 2) Int_0^1 mu' H(mu') / (mu + mu') dmu',
// discretised on Gauss-Legendre nodes of [0, 1] and solved by fixed-point
// iteration. The standard form H = 1 + (a/2) mu H Int H / (mu + mu') converges
// ever more slowly as a -> 1 (its iteration map has slope 1 there). The
// alternative form converges fast for a < 1; at a = 1 its map sends c H to
// H / c, an undamped oscillation of the overall scale, so each step takes the
// mean of the old and new iterate, which removes that mode (slope -1 becomes 0)
// and leaves the fixed point unchanged. H at any mu comes from the same
// right-hand side (Nystrom), so it is as accurate as the node values.
#include <cmath>
#include <cstddef>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lbl/core/validate.hpp"

namespace lbl::analysis {

/// Gauss-Legendre nodes and weights on [0, 1].
struct GaussLegendre {
    std::vector<double> x, w;

    explicit GaussLegendre(int n) {
        require_positive("Gauss-Legendre nodes", n);
        x.resize(std::size_t(n));
        w.resize(std::size_t(n));
        for (int i = 0; i < n; ++i) {
            // Newton's method on P_n from the Chebyshev-like first guess.
            double t = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
            double dp = 1;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1, p1 = t;
                for (int k = 2; k <= n; ++k) {
                    const double p2 = ((2.0 * k - 1) * t * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                if (n == 1) p0 = 1;
                dp = n * (t * p1 - p0) / (t * t - 1);
                const double step = p1 / dp;
                t -= step;
                if (std::abs(step) < 1e-16) break;
            }
            // Recompute the derivative at the converged node for the weight.
            double p0 = 1, p1 = t;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2.0 * k - 1) * t * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (t * p1 - (n == 1 ? 1.0 : p0)) / (t * t - 1);
            x[std::size_t(i)] = 0.5 * (1 - t);
            w[std::size_t(i)] = 1.0 / ((1 - t * t) * dp * dp);  // half of 2 / ((1 - t^2) P'^2)
        }
    }
};

class HFunction {
public:
    /// albedo in [0, 1]; nodes: Gauss-Legendre points on [0, 1].
    explicit HFunction(double albedo, int nodes = 200) : a_(albedo), q_(nodes) {
        require_in_range("albedo", albedo, Range{0.0, 1.0});
        const std::size_t n = q_.x.size();
        h_.assign(n, 1.0);
        std::vector<double> next(n);
        const double root = std::sqrt(1 - a_);
        for (iterations_ = 1; iterations_ <= 100000; ++iterations_) {
            double change = 0;
            for (std::size_t i = 0; i < n; ++i) {
                next[i] = 0.5 * (h_[i] + 1.0 / (root + integral(q_.x[i])));
                change = std::max(change, std::abs(next[i] - h_[i]));
            }
            h_.swap(next);
            if (change < 1e-15) break;
        }
    }

    [[nodiscard]] double albedo() const { return a_; }
    [[nodiscard]] int iterations() const { return iterations_; }
    [[nodiscard]] double operator()(double mu) const {
        require_in_range("mu", mu, Range{0.0, 1.0});
        return 1.0 / (std::sqrt(1 - a_) + integral(mu));
    }
    /// Int_0^1 H(mu) mu^k dmu on the nodes.
    [[nodiscard]] double moment(int k) const {
        double s = 0;
        for (std::size_t i = 0; i < h_.size(); ++i) s += q_.w[i] * h_[i] * std::pow(q_.x[i], k);
        return s;
    }
    /// Semi-infinite medium, collimated normal incidence: R = 1 - H(1) sqrt(1 - a).
    [[nodiscard]] double normal_reflectance() const { return 1 - (*this)(1.0) * std::sqrt(1 - a_); }
    /// Semi-infinite medium, diffuse incidence: R = 1 - 2 sqrt(1 - a) Int_0^1 H mu dmu.
    [[nodiscard]] double diffuse_reflectance() const { return 1 - 2 * std::sqrt(1 - a_) * moment(1); }

private:
    [[nodiscard]] double integral(double mu) const {
        double s = 0;
        for (std::size_t j = 0; j < h_.size(); ++j) s += q_.w[j] * q_.x[j] * h_[j] / (mu + q_.x[j]);
        return 0.5 * a_ * s;
    }

    double a_;
    GaussLegendre q_;
    std::vector<double> h_;
    int iterations_ = 0;
};

}  // namespace lbl::analysis
