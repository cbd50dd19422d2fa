#pragma once
// A source inside the lattice: after each site's collision, every step,
//   f_i(site) += strength(site) share_i.
// The physical model lights a sun between the lattice's directions this way
// (scene/lighting.hpp): the sun's beam is marched exactly to every site and its
// first collisions there are the source, where an inflow would fan the beam out
// over up to three directions. The kernels read it through SourcedDensity, one
// kernel with or without a source (a strength of nullptr: none).
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace lbl {

struct Source {
    std::vector<float> strength;  ///< per site: population added per step, over all directions
    std::vector<double> share;    ///< per direction: its part of the strength (they sum to 1)

    /// Refuses a source that does not fit a lattice of `sites` sites and `q` directions.
    void validate(std::size_t sites, int q) const {
        if (strength.size() != sites)
            throw std::invalid_argument("a source of " + std::to_string(strength.size()) + " sites for a lattice of " +
                                        std::to_string(sites));
        if (share.size() != std::size_t(q))
            throw std::invalid_argument("a source over " + std::to_string(share.size()) + " directions for a lattice of " +
                                        std::to_string(q));
        double sum = 0;
        for (double s : share) {
            if (!(s >= 0) || !std::isfinite(s)) throw std::invalid_argument("a source's share must be finite and >= 0");
            sum += s;
        }
        if (std::abs(sum - 1) > 1e-9) throw std::invalid_argument("a source's shares must sum to 1");
        for (float s : strength)
            if (!(s >= 0) || !std::isfinite(s)) throw std::invalid_argument("a source's strength must be finite and >= 0");
    }
};

/// A density (UniformDensity, DensityField, SparseDensity) with an optional Source.
template <class Density>
class SourcedDensity : public Density {
public:
    static constexpr int max_q = 27;

    /// `source` (nullptr: none) must outlive this; its light enters at `scale` times its strength
    /// (a lattice that stores its populations scaled, backend/cpu/scene_backend.hpp).
    SourcedDensity(const Density& density, const Source* source, int q, double scale = 1.0)
        : Density(density), source_(source), q_(q) {
        if (!source) return;
        if (q > max_q) throw std::invalid_argument("a source over more than 27 directions");
        strength_ = source->strength.data();
        set_scale(scale);
    }
    void set_scale(double scale) {
        if (!source_) return;
        for (int i = 0; i < q_; ++i)
            share_[std::size_t(i)] = static_cast<float>(source_->share[std::size_t(i)] * scale);
    }
    /// Per site, or nullptr for no source.
    [[nodiscard]] const float* source() const { return strength_; }
    [[nodiscard]] float share(int i) const { return share_[std::size_t(i)]; }

private:
    const Source* source_ = nullptr;
    int q_ = 0;
    const float* strength_ = nullptr;
    std::array<float, max_q> share_{};
};

}  // namespace lbl
