#pragma once
// Empty blocks of a density field. At density 0 the seed collisions are the
// identity bit for bit (f + 0 * x = f, and the rest balance adds S - S = 0),
// so a step only has to stream such sites. The mask is computed once.
//
// A block is a segment of 16 consecutive sites of a row (the rows of the
// lattice layouts, along x, starting at x = 0). Every SIMD group of the CPU
// step (1, 4, 8 or 16 sites from a multiple of its width) lies inside one
// block, so one byte per group decides, and no group is split into a part
// that collides and one that does not. A finer mask would tie it to one SIMD
// width; whole rows or 3-D tiles would skip less at a cloud's ragged edge.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lbl/core/density_field.hpp"
#include "lbl/layout/layout.hpp"

namespace lbl {

class BlockMask {
public:
    static constexpr long long block_sites = static_cast<long long>(RowGeometry::max_lanes);

    template <std::floating_point T>
    explicit BlockMask(const DensityField<T>& density)
        : extents_(density.extents()), per_row_((extents_.nx + block_sites - 1) / block_sites) {
        const long long rows = extents_.ny * extents_.nz;
        empty_.assign(static_cast<std::size_t>(rows * per_row_), 1);
        for (long long r = 0; r < rows; ++r)
            for (long long x = 0; x < extents_.nx; ++x)
                if (density[static_cast<std::size_t>(r * extents_.nx + x)] != T(0))
                    empty_[static_cast<std::size_t>(r * per_row_ + x / block_sites)] = 0;
        for (std::uint8_t e : empty_) empty_count_ += e;
    }

    /// Whether the block holding site x of `row` has density 0 throughout.
    [[nodiscard]] bool empty(std::size_t row, long long x) const {
        return empty_[row * static_cast<std::size_t>(per_row_) + static_cast<std::size_t>(x / block_sites)] != 0;
    }
    [[nodiscard]] const Extents& extents() const { return extents_; }
    [[nodiscard]] std::size_t blocks() const { return empty_.size(); }
    [[nodiscard]] std::size_t empty_blocks() const { return empty_count_; }
    [[nodiscard]] double empty_fraction() const { return double(empty_count_) / double(empty_.size()); }

private:
    Extents extents_;
    long long per_row_;
    std::vector<std::uint8_t> empty_;
    std::size_t empty_count_ = 0;
};

/// A density field with its empty blocks known: the CPU step streams them without a collision.
/// It refers to the field, which must outlive it.
template <std::floating_point T = float>
class SparseDensity {
public:
    using value_type = T;

    explicit SparseDensity(const DensityField<T>& field) : field_(&field), mask_(field) {}

    [[nodiscard]] const Extents& extents() const { return field_->extents(); }
    [[nodiscard]] T operator[](std::size_t site) const { return (*field_)[site]; }
    [[nodiscard]] const T* data() const { return field_->data(); }
    [[nodiscard]] const DensityField<T>& field() const { return *field_; }
    [[nodiscard]] const BlockMask& mask() const { return mask_; }

private:
    const DensityField<T>* field_;
    BlockMask mask_;
};

}  // namespace lbl
