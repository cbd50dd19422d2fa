#pragma once
// Small helpers shared by the tests: deterministic random fields and runs.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <lbl/lattice.hpp>

namespace lbl::test {

template <class Lat>
void fill_random(Lat& lattice, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t s = 0; s < lattice.sites(); ++s)
        for (int i = 0; i < Lat::q; ++i) lattice(s, i) = static_cast<typename Lat::value_type>(u(rng));
}

template <class T = float>
DensityField<T> random_density(Extents e, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<T> v(e.sites());
    for (auto& x : v) x = static_cast<T>(u(rng));
    return DensityField<T>(e, std::move(v));
}

/// Populations in layout-independent order (site-major, direction-minor).
/// A density field with f(x, y, z) at each site.
template <class F>
DensityField<float> density_field(Extents e, F&& f) {
    std::vector<float> v(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) v[e.site(x, y, z)] = static_cast<float>(f(x, y, z));
    return DensityField<float>(e, std::move(v));
}

template <class Lat>
std::vector<typename Lat::value_type> canonical(const Lat& lattice) {
    std::vector<typename Lat::value_type> out;
    out.reserve(lattice.sites() * Lat::q);
    for (std::size_t s = 0; s < lattice.sites(); ++s)
        for (int i = 0; i < Lat::q; ++i) out.push_back(lattice(s, i));
    return out;
}

/// The larger of a running worst and x, keeping a NaN: std::max(worst, NaN) is worst, so a
/// comparison that NaN everywhere should fail would pass.
inline double worst_of(double worst, double x) {
    if (std::isnan(worst) || std::isnan(x)) return std::numeric_limits<double>::quiet_NaN();
    return std::max(worst, x);
}

/// Largest |a - b| over every population, relative to the site density of `a` (same extents).
template <class LatA, class LatB>
double largest_population_difference(const LatA& a, const LatB& b) {
    double worst = 0.0;
    for (std::size_t s = 0; s < a.sites(); ++s) {
        const double scale = a.site_density(s);
        for (int i = 0; i < LatA::q; ++i) worst = worst_of(worst, std::abs(double(b(s, i)) - double(a(s, i))) / scale);
    }
    return worst;
}

template <class T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace lbl::test
