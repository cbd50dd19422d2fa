#pragma once
// A scene kernel's stepper on one part of a Domain (core/domain.hpp): its lattice
// is the part's local lattice (Block::local()), and after every step the
// populations that cross into a neighbouring part are copied into its halo, so
// that every owned site is updated from the same values as in one process, bit
// for bit. In one process it is the stepper itself.
//
// Two-buffer lattices get, after each step, the populations crossing into the
// block copied into their halos. In place (the AA pattern, streaming.hpp) the
// steps alternate. After a local step (even count) the next step reads f_i of a
// halo site from its slot opp(i): the owned sites along each face send those
// slots of the directions crossing to the neighbour. After a neighbour step (odd
// count) each site has written f_i into slot i of the site at r + c_i, some of
// them in the halo: those go back to the part that owns the site, into its owned
// sites' slots (the halo sites' own writes there, from halo values, are
// overwritten). Axes go x, y, z in turn both ways, so edges and corners travel
// through the halos.
#include <array>
#include <chrono>
#include <cstddef>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include "lbl/core/buffer.hpp"
#include "lbl/core/decomposition.hpp"
#include "lbl/core/domain.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::scene {

/// Driven by iterate_to_steady_state as a DistributedStepper (steady_state.hpp): its residual and
/// guard see the sites this part owns, summed over the parts.
class DomainStepper {
public:
    DomainStepper(const Domain& domain, std::unique_ptr<SceneStepper> stepper, const LatticeInfo& lattice)
        : domain_(domain), stepper_(std::move(stepper)), crossing_(crossing_directions(lattice.velocities)) {
        const Extents l = domain.block().local(), e = stepper_->extents();
        if (e.nx != l.nx || e.ny != l.ny || e.nz != l.nz)
            throw std::invalid_argument("a stepper over a domain's parts steps the part's local lattice");
        if (!domain.whole() && !stepper_->planes())
            throw std::invalid_argument(
                "this lattice cannot be one part of several (its backend and storage "
                "exchange no halos: the CPU backend's float lattices do)");
        const auto& c = lattice.velocities;
        opposite_.resize(c.size());
        for (std::size_t i = 0; i < c.size(); ++i)
            for (std::size_t j = 0; j < c.size(); ++j)
                if (c[j][0] == -c[i][0] && c[j][1] == -c[i][1] && c[j][2] == -c[i][2]) opposite_[i] = int(j);
    }

    void advance(long long steps) {
        if (domain_.whole()) {
            stepper_->advance(steps);
            return;
        }
        for (long long t = 0; t < steps; ++t) {
            stepper_->advance(1);
            exchange();
        }
    }
    /// The population count of the sites this part owns (the residual's and the guard's field).
    void density(std::vector<float>& rho) const {
        if (domain_.whole()) {
            stepper_->density(rho);
            return;
        }
        stepper_->density(local_);
        owned_part(domain_.block(), local_, rho);
    }
    /// The fluence on the local lattice, halos filled.
    void fluence(std::vector<float>& out) {
        stepper_->fluence(out);
        fill_halo(std::span<float>(out), 1);
    }
    /// The fluence by direction on the local lattice (of `directions` only, where not empty), halos filled.
    void directional_fluence(Buffer<float>& out, std::span<const int> directions) {
        stepper_->directional_fluence(out, directions);
        const int n = directions.empty() ? int(opposite_.size()) : int(directions.size());
        fill_halo(std::span<float>(out.data(), out.size()), n);
    }
    [[nodiscard]] std::size_t sites() const { return domain_.block().owned_extents().sites(); }
    [[nodiscard]] Extents extents() const { return domain_.block().owned_extents(); }
    [[nodiscard]] std::array<long long, 3> origin() const { return domain_.block().begin; }
    [[nodiscard]] bool rounds_stochastically() const { return stepper_->rounds_stochastically(); }
    void sum_over_ranks(std::span<double> values) const { domain_.sum(values); }
    /// Bytes this part sent per step, on average; seconds spent exchanging in all.
    [[nodiscard]] double halo_bytes_per_step() const { return steps_ ? bytes_ / double(steps_) : 0.0; }
    [[nodiscard]] double communication_seconds() const { return seconds_; }

private:
    void exchange() {
        const auto start = std::chrono::steady_clock::now();
        PlaneAccess& planes = *stepper_->planes();
        const Extents e = stepper_->extents();
        const bool in_place = planes.stored_in_place();
        const bool odd = planes.steps_taken() % 2 != 0;
        const bool back = in_place && odd;      // a neighbour step: halo slots back to their owners
        const bool swapped = in_place && !odd;  // a local step: f_i in slot opp(i)
        auto slots = [&](int a, int side) {
            slots_ = crossing_[std::size_t(a)][std::size_t(side)];
            if (swapped)
                for (int& k : slots_) k = opposite_[std::size_t(k)];
            return std::span<const int>(slots_);
        };
        auto halo_plane = [&](int a, int side) { return side == 0 ? 0LL : e[a] - 1; };
        auto owned_plane = [&](int a, int side) { return side == 0 ? 1LL : e[a] - 2; };
        bytes_ += domain_.exchange_faces(
            [&](int a, int side, std::vector<float>& out) {
                planes.read_plane(a, back ? halo_plane(a, side) : owned_plane(a, side), slots(a, side), out);
            },
            [&](int a, int side, const std::vector<float>& in) {
                // What comes from the neighbour at `side` crosses towards the other side.
                planes.write_plane(a, back ? owned_plane(a, side) : halo_plane(a, side), slots(a, 1 - side), in);
            });
        ++steps_;
        seconds_ += since(start);
    }
    void fill_halo(std::span<float> field, int components) {
        const auto start = std::chrono::steady_clock::now();
        domain_.fill_halo(field, components);
        seconds_ += since(start);
    }
    static double since(std::chrono::steady_clock::time_point start) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    const Domain& domain_;
    std::unique_ptr<SceneStepper> stepper_;
    CrossingDirections crossing_;
    std::vector<int> opposite_, slots_;
    mutable std::vector<float> local_;
    double bytes_ = 0.0, seconds_ = 0.0;
    long long steps_ = 0;
};

}  // namespace lbl::scene
