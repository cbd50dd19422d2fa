#pragma once
// A Domain (core/domain.hpp) over MPI ranks: a rank is a part, its block the
// CartesianGrid's, and the collectives MPI's. With it the lighting, the sun's
// march and the renderer run over ranks as they run in one process.
#include <mpi.h>

#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/domain.hpp"
#include "lbl/mpi/distributed_lattice.hpp"

namespace lbl::mpi {

/// Refuses a collective of more values than MPI's counts (int) hold.
inline int count_of(std::size_t n) {
    if (n > std::size_t(std::numeric_limits<int>::max()))
        throw std::invalid_argument("a collective over MPI ranks of " + std::to_string(n) +
                                    " values: MPI counts at most 2147483647 (2^31 - 1)");
    return int(n);
}

/// Refuses an image over ranks of more pixels than MPI's counts (int) hold.
inline void require_pixels_over_ranks(long long width, long long height) {
    if (double(width) * double(height) > double(std::numeric_limits<int>::max()))
        throw std::invalid_argument("a " + std::to_string(width) + " x " + std::to_string(height) +
                                    " image: over MPI ranks an image has at most 2147483647 (2^31 - 1) pixels");
}

class RankDomain final : public Domain {
public:
    /// The ranks of `grid`, which must outlive the domain.
    explicit RankDomain(const CartesianGrid& grid) : grid_(grid) {}

    [[nodiscard]] int parts() const override { return grid_.ranks(); }
    [[nodiscard]] int part() const override { return grid_.rank(); }
    [[nodiscard]] const Block& block() const override { return grid_.block(); }
    [[nodiscard]] Block block_of(int part) const override { return grid_.block_of(part); }
    [[nodiscard]] const CartesianGrid& grid() const { return grid_; }

    void sum(std::span<double> values) const override { sum_over_ranks(grid_.comm(), values); }
    [[nodiscard]] double largest(double value) const override { return largest_over_ranks(grid_.comm(), value); }
    void sum_into(int to, std::span<const double> values, std::span<double> total) const override {
        if (grid_.rank() == to && total.size() != values.size())
            throw std::invalid_argument("a sum over ranks into a field of another size");
        require_success(MPI_Reduce(values.data(), grid_.rank() == to ? total.data() : nullptr, count_of(values.size()),
                                   MPI_DOUBLE, MPI_SUM, to, grid_.comm()),
                        "MPI_Reduce");
    }
    void broadcast(int from, std::span<unsigned char> bytes) const override {
        require_success(MPI_Bcast(bytes.data(), count_of(bytes.size()), MPI_UNSIGNED_CHAR, from, grid_.comm()),
                        "MPI_Bcast");
    }
    void gather(std::span<const double> mine, std::span<double> all) const override {
        if (all.size() != mine.size() * std::size_t(grid_.ranks()))
            throw std::invalid_argument("a gather over ranks into a field of another size");
        const int n = count_of(mine.size());
        require_success(MPI_Allgather(mine.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, grid_.comm()),
                        "MPI_Allgather");
    }
    void fill_halo(std::span<float> field, int components, long long width) const override {
        exchange_halo(grid_, field, components, floats_, width);
    }
    void fill_halo(std::span<std::uint8_t> field, int components, long long width) const override {
        exchange_halo(grid_, field, components, bytes_, width);
    }
    double exchange_faces(const Pack& pack, const Unpack& unpack) const override {
        return mpi::exchange_faces<float>(grid_, faces_, pack, unpack);
    }

private:
    const CartesianGrid& grid_;
    mutable FaceBuffers<float> floats_, faces_;
    mutable FaceBuffers<std::uint8_t> bytes_;
};

}  // namespace lbl::mpi
