#pragma once
// What a phase function becomes on the lattice: the discrete mean cosine
//   g_j = sum_i P_ij n_i . n_j
// of the column-normalised redistribution P for each source direction j.
// Column normalisation conserves energy but not the continuous g.
#include <array>

#include "lbl/collision/seed_coefficients.hpp"

namespace lbl::analysis {

template <Descriptor D, class Phase>
std::array<double, D::q> discrete_mean_cosine(const Phase& phase) {
    const Matrix<D> p = phase_redistribution<D>(phase);
    std::array<double, D::q> g{};
    for (int j = 0; j < D::q; ++j) {
        if (direction_class<D>[j] == DirectionClass::rest) continue;
        for (int i = 0; i < D::q; ++i) g[j] += p(i, j) * cosine<D>(i, j);
    }
    return g;
}

/// Discrete mean cosine for source directions of one class (identical within a class by symmetry).
template <Descriptor D, class Phase>
double discrete_mean_cosine(const Phase& phase, DirectionClass k) {
    const auto g = discrete_mean_cosine<D>(phase);
    for (int j = 0; j < D::q; ++j)
        if (direction_class<D>[j] == k) return g[j];
    throw std::invalid_argument(std::string(D::name) + " has no " + std::string(to_string(k)) + " direction");
}

}  // namespace lbl::analysis
