#pragma once
// What the sweep solver (scene/sweep_solver.hpp) asks of a backend's lattice,
// and the coarse grid its acceleration balances light on.
//
// The coarse grid groups the sites into cells of block^3 sites. Of a lattice
// field f it takes, per cell C, the light M_C = sum f_i over C's sites, and
// U_{C->B}, the part of it that one step moves into cell B (C itself or one of
// its 26 neighbours; what leaves through an open face is lost).
#include <algorithm>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/buffer.hpp"
#include "lbl/core/extents.hpp"

namespace lbl::scene {

struct CoarseGrid {
    static constexpr int neighbours = 27;  ///< a cell and the 26 around it

    Extents fine;
    int block = 4;
    Extents cells;

    CoarseGrid() = default;
    CoarseGrid(const Extents& e, int block_sites) : fine(e), block(block_sites) {
        if (block < 1) throw std::invalid_argument("coarse cells of " + std::to_string(block) + " sites: must be >= 1");
        auto count = [&](long long n) { return (n + block - 1) / block; };
        cells = Extents{count(e.nx), count(e.ny), count(e.nz)};
    }
    [[nodiscard]] std::size_t size() const { return cells.sites(); }
    /// The slot of the neighbour at cell offset (dx, dy, dz), each in {-1, 0, 1}.
    static constexpr int offset_slot(int dx, int dy, int dz) { return (dz + 1) * 9 + (dy + 1) * 3 + (dx + 1); }
    static constexpr int offset_of(int slot, int axis) {
        const int d[3] = {slot % 3 - 1, slot / 3 % 3 - 1, slot / 9 - 1};
        return d[axis];
    }
};

/// A field's light per coarse cell and what one step moves between cells.
struct CoarseBalance {
    std::vector<double> mass;      ///< M_C
    std::vector<double> transfer;  ///< U_{C->B}, CoarseGrid::neighbours per cell, by offset_slot

    void reset(const CoarseGrid& g) {
        mass.assign(g.size(), 0.0);
        transfer.assign(g.size() * CoarseGrid::neighbours, 0.0);
    }
};

/// A lattice solved by sweeps: the backend's part of the sweep solver.
class SceneSweeper {
public:
    virtual ~SceneSweeper() = default;
    /// One source iteration: a lattice step from the current field f, then along every direction i
    /// in upwind order f_i(r) += Lambda_ii(r) (new f_i(r - c_i) - old f_i(r - c_i)), which solves the
    /// light that stays on its direction exactly (backend/cpu/sweep.hpp). `stepped_mass`, when given,
    /// receives the light per coarse cell that the step left, before the sweeps.
    virtual void iterate(std::vector<double>* stepped_mass) = 0;
    /// The coarse balance of the field the last sweep left.
    virtual void balance(CoarseBalance& out) = 0;
    /// Adds to each coarse cell the light `added` (per cell, may be negative; nullptr: none), spread
    /// evenly over its sites and over the directions as isotropic light is; then the site
    /// densities sum_i f_i.
    virtual void finish(const std::vector<double>* added, std::vector<float>& density) = 0;
    /// Per coarse cell, what one step moves from light added so into each neighbour cell, per unit
    /// (CoarseGrid::neighbours each, as CoarseBalance::transfer); and its sites.
    [[nodiscard]] virtual const std::vector<double>& isotropic_transfer() const = 0;
    [[nodiscard]] virtual const std::vector<double>& sites_per_cell() const = 0;
    /// Per coarse cell, how much faster than isotropic light hopping one step between cells the
    /// lattice's light diffuses: D / D_hop, D the Green-Kubo diffusion coefficient at the cell's mean
    /// density, D_hop = block^2 / (2 A) sum_B t_{C->B} |B - C|^2 the hops' own, over the A axes
    /// light crosses (3, or 1 in a slab).
    [[nodiscard]] virtual const std::vector<double>& diffusion_scale() const = 0;
    /// Per coarse cell, 1 where no site holds medium: light there only streams.
    [[nodiscard]] virtual const std::vector<char>& empty_cells() const = 0;
    /// Per coarse cell: the light that enters through open faces per step, and that the source adds.
    [[nodiscard]] virtual const std::vector<double>& inflow_per_cell() const = 0;
    [[nodiscard]] virtual const std::vector<double>& source_per_cell() const = 0;
    [[nodiscard]] virtual const CoarseGrid& grid() const = 0;
    /// Light density per site as the renderer needs it, and by direction (as SceneStepper's).
    virtual void fluence(std::vector<float>& rho) = 0;
    virtual void directional_fluence(Buffer<float>& out, std::span<const int> directions) = 0;
    [[nodiscard]] virtual std::size_t sites() const = 0;
    [[nodiscard]] virtual Extents extents() const = 0;
};

}  // namespace lbl::scene
