#pragma once
// Per-site density of the scattering medium in [0, 1], scaling Omega at each
// site as in the seed. Site order is the lattice's: x fastest.
#include <cmath>
#include <concepts>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lbl/core/extents.hpp"

namespace lbl {

/// A homogeneous medium: density 1 at every site (a kernel given it reads no density).
struct UniformDensity {};

template <std::floating_point T = float>
class DensityField {
public:
    using value_type = T;

    DensityField(Extents extents, std::vector<T> values) : extents_(extents), values_(std::move(values)) {
        extents_.validate();
        if (values_.size() != extents_.sites()) {
            std::ostringstream s;
            s << "density field has " << values_.size() << " values for a lattice of " << extents_.nx << " x "
              << extents_.ny << " x " << extents_.nz << " = " << extents_.sites() << " sites";
            throw std::invalid_argument(s.str());
        }
        for (std::size_t i = 0; i < values_.size(); ++i) {
            const T v = values_[i];
            if (v >= T(0) && v <= T(1)) continue;
            const long long x = static_cast<long long>(i) % extents_.nx;
            const long long y = static_cast<long long>(i) / extents_.nx % extents_.ny;
            const long long z = static_cast<long long>(i) / extents_.nx / extents_.ny;
            std::ostringstream s;
            s << "density at site (" << x << ", " << y << ", " << z << ") = " << v
              << (std::isnan(v) ? " is not a number; the valid range is [0, 1]" : " is outside the valid range [0, 1]");
            throw std::invalid_argument(s.str());
        }
    }

    [[nodiscard]] const Extents& extents() const { return extents_; }
    [[nodiscard]] T operator[](std::size_t site) const { return values_[site]; }
    [[nodiscard]] const std::vector<T>& values() const { return values_; }
    [[nodiscard]] const T* data() const { return values_.data(); }

private:
    Extents extents_;
    std::vector<T> values_;
};

}  // namespace lbl
