#pragma once
// The population field of a lattice: nx x ny x nz sites x q directions in a
// chosen layout, in two buffers (current and next) or one (in-place
// streaming), the boundary kind per axis and the inflow per direction for
// open faces.
#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/buffer.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/system_memory.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/descriptor/descriptor.hpp"
#include "lbl/layout/layout.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/streaming/streaming.hpp"

namespace lbl {

template <Descriptor D, Layout L = layout::SoA, PopulationType T = float,
          streaming::Pattern S = streaming::two_buffer>
class Lattice {
public:
    using descriptor = D;
    using layout_type = L;
    using value_type = T;
    using streaming_pattern = S;
    static constexpr bool in_place = std::is_same_v<S, streaming::in_place>;
    static constexpr int q = D::q;
    using mapping_type = typename L::template mapping<q>;
    using buffer_type = Buffer<T>;

    explicit Lattice(Extents extents, Boundaries boundaries = Boundaries::periodic())
        : extents_((extents.validate(), require_memory_for(extents), extents)),
          boundaries_(boundaries),
          mapping_(extents_),
          current_(mapping_.size()),
          next_(in_place ? 0 : current_.size()) {
        fill_parallel(current_, T(0));
        fill_parallel(next_, T(0));
        for (int a = D::d; a < 3; ++a)
            if (extents_[a] != 1 && !boundaries_.is_periodic(a))
                throw std::invalid_argument(std::string(D::name) + " has no velocity along axis " + std::to_string(a) +
                                            ", so that axis must be periodic");
    }

    /// The bytes a lattice of these extents allocates (one buffer in place, two otherwise): what a
    /// memory budget asks of it before it is made.
    [[nodiscard]] static double bytes(const Extents& e) {
        const double buffers = in_place ? 1.0 : 2.0;
        // Past any memory the rows' padding does not matter, and the mapping's products would
        // overflow 64 bits.
        if (const double values = e.site_count() * double(D::q); values > 0x1p56)
            return double(sizeof(T)) * values * buffers;
        return double(sizeof(T)) * double(mapping_type(e).size()) * buffers;
    }

    /// Refuses (MemoryRefused) a lattice of these extents that cannot fit in the memory available,
    /// before it is allocated. Below 64 MiB nothing is checked: no budget is that tight.
    static void require_memory_for(const Extents& e) {
        if (const double need = bytes(e); need > 0x1p26)
            require_memory("a " + std::string(D::name) + " lattice of " + std::to_string(e.nx) + " x " +
                               std::to_string(e.ny) + " x " + std::to_string(e.nz) + " sites",
                           need);
    }

    [[nodiscard]] const Extents& extents() const { return extents_; }
    [[nodiscard]] const Boundaries& boundaries() const { return boundaries_; }
    [[nodiscard]] std::size_t sites() const { return extents_.sites(); }
    [[nodiscard]] std::size_t site(long long x, long long y, long long z) const { return extents_.site(x, y, z); }

    [[nodiscard]] const mapping_type& mapping() const { return mapping_; }
    /// Buffer index of the post-collision population f_i of a site. In place, it lives in slot
    /// opp(i) and only between steps of even count: the odd ones hold streamed values.
    [[nodiscard]] std::size_t index(std::size_t site, int i) const {
        if constexpr (in_place) {
            if (steps_ % 2 != 0)
                throw std::logic_error(
                    "an in-place lattice holds its populations after an even number of steps; "
                    "site densities are available after every step");
            return mapping_(site, D::opposite[i]);
        } else {
            return mapping_(site, i);
        }
    }
    [[nodiscard]] T& operator()(std::size_t site, int i) { return current_[index(site, i)]; }
    [[nodiscard]] T operator()(std::size_t site, int i) const { return current_[index(site, i)]; }
    /// Slot k of a site as stored, whichever population the pattern keeps there after the steps
    /// taken (streaming.hpp): what a halo exchange over ranks copies (mpi/).
    [[nodiscard]] T& slot(std::size_t site, int k) { return current_[mapping_(site, k)]; }
    [[nodiscard]] T slot(std::size_t site, int k) const { return current_[mapping_(site, k)]; }

    /// Photon density of a site, u = sum_i f_i (accumulated in double). In place after an odd
    /// number t of steps it is the density streamed in for step t + 1 (see streaming.hpp).
    [[nodiscard]] double site_density(std::size_t site) const {
        double u = 0.0;
        for (int i = 0; i < q; ++i) u += static_cast<double>(current_[mapping_(site, i)]);
        return u;
    }
    [[nodiscard]] std::vector<double> site_densities() const {
        std::vector<double> u(sites());
        for (std::size_t s = 0; s < u.size(); ++s) u[s] = site_density(s);
        return u;
    }
    /// Site densities in site order, summed direction by direction along rows (fast in every layout).
    void site_densities(std::vector<float>& out) const {
        std::array<double, q> ones{};
        ones.fill(1.0);
        site_densities(out, ones);
    }
    /// Weighted site densities sum_i weight_i f_i (a collision's fluence_weights).
    void site_densities(std::vector<float>& out, const std::array<double, q>& weight) const {
        std::array<float, q> w{};
        for (int i = 0; i < q; ++i) w[i] = static_cast<float>(weight[i]);
        reserve_huge(out, sites());
        out.assign(sites(), 0.0f);
        const long long nx = extents_.nx, rows = extents_.ny * extents_.nz;
#pragma omp parallel for schedule(static) if (sites() >= 4096)
        for (long long row = 0; row < rows; ++row) {
            float* u = out.data() + row * nx;
            for (int i = 0; i < q; ++i)
                for (long long x = 0; x < nx; ++x)
                    u[x] += w[i] * static_cast<float>(current_[mapping_.index(std::size_t(row), x, i)]);
        }
    }
    /// weight_i f_i per site and direction, site-major (out[s q + i]), after any number of steps:
    /// in place, after an odd count, what streamed into the site along i (as site_density).
    /// Of the given directions only (in their order) where `directions` is not empty. Written by
    /// every thread: a Buffer's pages are first touched in parallel.
    template <class A>
    void site_directions(std::vector<float, A>& out, const std::array<double, q>& weight,
                         std::span<const int> directions = {}) const {
        std::array<int, q> all{};
        for (int i = 0; i < q; ++i) all[std::size_t(i)] = i;
        if (directions.empty()) directions = all;
        const std::size_t n = directions.size();
        std::array<float, q> w{};
        std::array<int, q> slot{};
        for (std::size_t k = 0; k < n; ++k) {
            const int i = directions[k];
            if (i < 0 || i >= q) throw std::out_of_range("site_directions: direction " + std::to_string(i));
            w[k] = static_cast<float>(weight[std::size_t(i)]);
            slot[k] = in_place && steps_ % 2 == 0 ? D::opposite[i] : i;
        }
        out.clear();
        reserve_huge(out, sites() * n);
        out.resize(sites() * n);
        const long long nx = extents_.nx, rows = extents_.ny * extents_.nz;
#pragma omp parallel for schedule(static) if (sites() >= 4096)
        for (long long row = 0; row < rows; ++row) {
            float* u = out.data() + std::size_t(row * nx) * n;
            for (std::size_t k = 0; k < n; ++k)
                for (long long x = 0; x < nx; ++x)
                    u[std::size_t(x) * n + k] =
                        w[k] * static_cast<float>(current_[mapping_.index(std::size_t(row), x, slot[k])]);
        }
    }
    /// Total photon count, summed in double.
    [[nodiscard]] double total() const {
        double sum = 0.0;
        for (std::size_t s = 0; s < sites(); ++s) sum += site_density(s);
        return sum;
    }

    /// Every population of every site set to `value`.
    void fill(T value) {
        for (std::size_t s = 0; s < sites(); ++s)
            for (int i = 0; i < q; ++i) (*this)(s, i) = value;
    }

    /// Set all q populations of one site.
    void set_site(std::size_t site, const std::array<double, q>& f) {
        for (int i = 0; i < q; ++i) (*this)(site, i) = static_cast<T>(f[i]);
    }

    /// Value entering the lattice in direction i through any open face.
    void set_inflow(int i, double value) {
        require_in_range("inflow[" + std::to_string(i) + "]", value, Range{0.0, infinity});
        inflow_.at(static_cast<std::size_t>(i)) = static_cast<T>(value);
    }
    [[nodiscard]] const std::array<T, q>& inflow() const { return inflow_; }

    /// The raw buffers, in the layout's order, including row padding and halo.
    [[nodiscard]] std::span<const T> populations() const { return current_; }
    [[nodiscard]] std::span<T> populations() { return current_; }
    [[nodiscard]] std::span<T> next_populations() { return next_; }

    /// Make the buffer just written the current one (the ping-pong of the seed); in place, count the step.
    void swap_buffers() {
        if constexpr (!in_place) current_.swap(next_);
        ++steps_;
    }
    [[nodiscard]] long long steps() const { return steps_; }

private:
    Extents extents_;
    Boundaries boundaries_;
    mapping_type mapping_;
    buffer_type current_;
    buffer_type next_;
    std::array<T, q> inflow_{};
    long long steps_ = 0;
};

}  // namespace lbl
