#pragma once
// Transport sweeps on the CPU: the backend's part of the sweep solver
// (scene/sweep_solver.hpp).
//
// The lattice's steady state is f_i(r) = [Lambda(r) g(r)]_i + s_i(r), with
// g_j(r) = f_j(r - c_j) (the inflow outside an open face). Split Lambda into its
// diagonal d and the rest: the light that stays on direction i crosses the
// lattice along c_i as f_i(r) = d_i(r) f_i(r - c_i) + (what scatters into i),
// which one pass in upwind order solves exactly given the scattered part. A
// source iteration therefore is one lattice step f' = Lambda g[f_old] + s
// followed by the sweep, in place,
//   f_i(r) = f'_i(r) + d_i(r) (f_i(r - c_i) - f_old_i(r - c_i)),
// whose fixed point is the step's (the bracket is then 0). It carries the
// uncollided light through the whole lattice in one iteration and the light in
// a forward-peaked phase's own direction with it; what changes direction takes
// one iteration per scattering, which the coarse balance accelerates.
//
// The directions are independent of one another and are swept in parallel, one
// thread each: plane by plane along z (c_z != 0), row by row along y (c_z = 0)
// or along the row (c = +-x). An axis periodic with one site across (the
// slab's x and y) is no axis for a sweep: the neighbour there is the site
// itself, and a direction with no other component is solved at the site,
// f_i = (f'_i - d_i f_old_i) / (1 - d_i). A periodic axis of more sites would
// close the lines on themselves: refused.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "lbl/analysis/diffusion.hpp"
#include "lbl/backend/cpu/stream_collide.hpp"
#include "lbl/collision/collision.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/core/source.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/scene/coarse_balance.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace lbl::cpu {

/// Lambda_ii at a site of medium density rho for every direction, as a V: the collision's own
/// `diagonal` where it has one (the physical model's, exact in density), else the seed's scaling
/// 1 + rho (Lambda_ii - 1) (collision.hpp).
template <class C>
class CollisionDiagonal {
public:
    static constexpr int q = C::q;

    explicit CollisionDiagonal(const C& collision) : collision_(collision) {
        const auto lambda = collision.lambda();
        for (int i = 0; i < q; ++i) lambda_[std::size_t(i)] = lambda(i, i);
    }

    template <class V>
    LBL_INLINE std::array<V, q> operator()(const V& density) const {
        if constexpr (requires { collision_.diagonal(density); }) {
            return collision_.diagonal(density);
        } else {
            using S = typename value_traits<V>::scalar_type;
            std::array<V, q> d;
            unroll<q>([&](auto i) { d[i] = lbl::fma(density, V(S(lambda_[i] - 1.0)), V(S(1))); });
            return d;
        }
    }

private:
    C collision_;
    std::array<double, q> lambda_{};
};

/// Green-Kubo D of a collision's direction chain at medium density rho, its columns scaled to sum
/// to 1 (what scatters, whatever is absorbed); infinity where light only streams.
template <class C>
double chain_diffusion_at(const C& collision, double rho) {
    using D = typename C::descriptor;
    constexpr int q = D::q;
    if (!(rho > 1e-6)) return std::numeric_limits<double>::infinity();
    Matrix<D> lambda = lambda_at_density(collision, rho);
    if constexpr (first_direction<C> == 1) {  // no light at rest: a chain that never enters it
        lambda.col(0).setConstant(1.0 / (q - 1));
        lambda(0, 0) = 0.0;
    }
    for (int j = 0; j < q; ++j) {
        const double sum = lambda.col(j).sum();
        if (sum > 0.0) lambda.col(j) /= sum;
    }
    try {
        const double d = analysis::diffusion_green_kubo<D>(lambda, 0);
        return d > 0.0 && std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
    } catch (const std::invalid_argument&) {
        return std::numeric_limits<double>::infinity();
    }
}

/// chain_diffusion_at of the sweeper's collision, as its maker computes it: the steps are built
/// once per instruction set, the dense solves behind D (setup, not the sweep) once.
using DiffusionByDensity = std::function<double(double)>;

/// The density a sweeper's steps read: with the source where the scene has one.
template <class Density>
using sweep_step_density =
    std::conditional_t<std::is_same_v<Density, UniformDensity>, UniformDensity, SourcedDensity<Density>>;

/// What a sweeper is, whatever its collision: a lattice of descriptor D storing T (float or
/// double), its coarse grid and the counts on it, Lambda_ii per site and class of direction, and
/// the sweeps, which read no collision. Directions before `first` (the rest direction of a
/// collision that leaves it out) are neither swept nor counted. Built once per descriptor, not
/// once per collision.
///
/// Lambda_ii depends on the site's density and on the direction's class only (axial, face or body
/// diagonal, rest), for every collision lbl has: it is kept per site and class, computed once (by
/// the Sweeper, from its collision). The sweep also adds up, as it writes each direction's final
/// values, the coarse balance of the new field (scene/coarse_balance.hpp), and the light per cell
/// of the step before it, each thread into its own accumulators.
template <Descriptor D, class StepDensity, PopulationType T, int first>
class SweepCore : public scene::SceneSweeper {
    static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>, "sweeps store float or double");

public:
    using lattice_type = Lattice<D, layout::SoA, T, streaming::two_buffer>;
    static constexpr int q = D::q;
    /// Per direction: its share of isotropic light (the collision's sky_weights) and its weight in
    /// the fluence (fluence_weights).
    struct Weights {
        std::array<double, D::q> sky{}, fluence{};
    };

    SweepCore(const SweepCore&) = delete;  // density_ refers to source_
    SweepCore& operator=(const SweepCore&) = delete;

    /// The balance the last sweep added up.
    void balance(scene::CoarseBalance& out) override { std::swap(out, balance_); }

    void finish(const std::vector<double>* added, std::vector<float>& rho) override {
        if (added && added->size() != grid_.size()) throw std::invalid_argument("finish: one value per coarse cell");
        const Extents e = lattice_.extents();
        reserve_huge(rho, e.sites());
        rho.assign(e.sites(), 0.0f);
        const auto& map = lattice_.mapping();
        T* f = lattice_.populations().data();
        const long long b = grid_.block, rows = e.ny * e.nz;
#pragma omp parallel for schedule(static) if (parallel_rows(e))
        for (long long r = 0; r < rows; ++r) {
            thread_local std::vector<T> per_site;
            per_site.resize(std::size_t(e.nx));
            if (added) {
                const std::size_t cell_row = cell_of_row(r % e.ny, r / e.ny);
                for (long long x = 0; x < e.nx; ++x) {
                    const std::size_t cell = cell_row + std::size_t(x / b);
                    per_site[std::size_t(x)] = static_cast<T>((*added)[cell] / cell_sites_[cell]);
                }
            }
            float* density = rho.data() + std::size_t(r * e.nx);
            for (int i = first; i < q; ++i) {
                T* fi = f + map.index(std::size_t(r), 0, i);
                if (added) {
                    const T share = static_cast<T>(isotropic_share_[std::size_t(i)]);
#pragma omp simd
                    for (long long x = 0; x < e.nx; ++x) fi[x] += share * per_site[std::size_t(x)];
                }
#pragma omp simd
                for (long long x = 0; x < e.nx; ++x) density[x] += static_cast<float>(fi[x]);
            }
        }
    }
    [[nodiscard]] const std::vector<double>& isotropic_transfer() const override { return isotropic_transfer_; }
    [[nodiscard]] const std::vector<double>& sites_per_cell() const override { return cell_sites_; }
    [[nodiscard]] const std::vector<double>& diffusion_scale() const override { return diffusion_scale_; }
    [[nodiscard]] const std::vector<char>& empty_cells() const override { return empty_cell_; }

    [[nodiscard]] const std::vector<double>& inflow_per_cell() const override { return inflow_cell_; }
    [[nodiscard]] const std::vector<double>& source_per_cell() const override { return source_cell_; }
    [[nodiscard]] const scene::CoarseGrid& grid() const override { return grid_; }
    void fluence(std::vector<float>& rho) override { lattice_.site_densities(rho, weights_.fluence); }
    void directional_fluence(Buffer<float>& out, std::span<const int> directions) override {
        lattice_.site_directions(out, weights_.fluence, directions);
    }
    [[nodiscard]] std::size_t sites() const override { return lattice_.sites(); }
    [[nodiscard]] Extents extents() const override { return lattice_.extents(); }
    [[nodiscard]] lattice_type& lattice() { return lattice_; }

protected:
    static constexpr int classes = 4;  // DirectionClass: rest, axial, diagonal, body diagonal

    /// Everything but Lambda_ii, which the Sweeper keeps next (keep_diagonal); `diffusion` is used
    /// while constructing only.
    template <class Density>
    SweepCore(const Extents& extents, const Boundaries& boundaries, const Density& density,
              std::span<const double> inflow, const Source* source, int block, const DiffusionByDensity& diffusion,
              const Weights& weights)
        : lattice_(extents, boundaries),
          source_(source ? std::optional<Source>(*source) : std::nullopt),
          density_(make_step_density(density, source_ ? &*source_ : nullptr)),
          grid_(extents, block > 0    ? block
                         : block == 0 ? int(std::max({extents.nx, extents.ny, extents.nz}))
                                      : coarse_cells_for(diffusion, density_, extents)),
          weights_(weights) {
        if (inflow.size() != std::size_t(q))
            throw std::invalid_argument("inflow for " + std::to_string(inflow.size()) + " directions; " +
                                        std::string(D::name) + " has " + std::to_string(q));
        if (source_) source_->validate(extents.sites(), q);
        if constexpr (!std::is_same_v<Density, UniformDensity>) check_density_extents(density, extents);
        for (int a = 0; a < 3; ++a)
            if (boundaries.is_periodic(a) && extents[a] > 1)
                throw std::invalid_argument("sweeps need open faces: axis " + std::to_string(a) + " is periodic over " +
                                            std::to_string(extents[a]) + " sites");
        for (int i = 0; i < q; ++i) lattice_.set_inflow(i, inflow[std::size_t(i)]);
        classify();
        count_inflow_and_source();
        count_isotropic_transfer();
        count_diffusion_scale(diffusion);
    }

    template <class Density>
    static StepDensity make_step_density(const Density& density, const Source* source) {
        if constexpr (std::is_same_v<Density, UniformDensity>) {
            if (source) throw std::invalid_argument("a source needs a density field");
            return density;
        } else {
            return StepDensity(density, source, q);
        }
    }

    /// Each direction's velocity with the components along one-site periodic axes taken out.
    void classify() {
        const Extents e = lattice_.extents();
        const Boundaries& b = lattice_.boundaries();
        for (int i = first; i < q; ++i)
            for (int a = 0; a < 3; ++a)
                effective_[std::size_t(i)][std::size_t(a)] = b.is_periodic(a) && e[a] == 1 ? 0 : velocity3(i, a);
    }
    static int velocity3(int i, int a) { return a < D::d ? D::c[i][a] : 0; }
    static int class_of(int i) { return static_cast<int>(direction_class<D>[std::size_t(i)]); }

    [[nodiscard]] std::size_t cell_of_row(long long y, long long z) const {
        const long long b = grid_.block;
        return std::size_t(((z / b) * grid_.cells.ny + y / b) * grid_.cells.nx);
    }

    void count_inflow_and_source() {
        const Extents e = lattice_.extents();
        const long long b = grid_.block;
        inflow_cell_.assign(grid_.size(), 0.0);
        source_cell_.assign(grid_.size(), 0.0);
        const auto& inflow = lattice_.inflow();
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y) {
                const std::size_t cell_row = cell_of_row(y, z);
                for (int i = first; i < q; ++i) {
                    const double in = double(inflow[std::size_t(i)]);
                    if (in == 0.0) continue;
                    const auto& c = effective_[std::size_t(i)];
                    const long long sy = y - c[1], sz = z - c[2];
                    if (sy < 0 || sy >= e.ny || sz < 0 || sz >= e.nz) {  // the whole row comes from outside
                        for (long long x = 0; x < e.nx; ++x) inflow_cell_[cell_row + std::size_t(x / b)] += in;
                    } else if (c[0] != 0) {  // the row's first site downstream
                        const long long x = c[0] > 0 ? 0 : e.nx - 1;
                        inflow_cell_[cell_row + std::size_t(x / b)] += in;
                    }
                }
                if (source_) {
                    double share = 0.0;
                    for (int i = first; i < q; ++i) share += double(static_cast<float>(source_->share[std::size_t(i)]));
                    for (long long x = 0; x < e.nx; ++x)
                        source_cell_[cell_row + std::size_t(x / b)] +=
                            share * double(source_->strength[e.site(x, y, z)]);
                }
            }
    }

    /// Isotropic light by direction (sky_weights, summing to 1), and where one step moves a unit
    /// of it spread over a cell.
    void count_isotropic_transfer() {
        double sum = 0.0;
        for (int i = first; i < q; ++i) sum += weights_.sky[std::size_t(i)];
        for (int i = first; i < q; ++i) isotropic_share_[std::size_t(i)] = weights_.sky[std::size_t(i)] / sum;
        const Extents e = lattice_.extents();
        const long long b = grid_.block;
        cell_sites_.assign(grid_.size(), 0.0);
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) cell_sites_[cell_of_row(y, z) + std::size_t(x / b)] += 1.0;
        // One unit per site, counted as the balance counts a field, then per unit of the cell's light.
        scene::CoarseBalance unit;
        unit.reset(grid_);
        std::vector<T> row(std::size_t(e.nx));
        for (int i = first; i < q; ++i) {
            std::fill(row.begin(), row.end(), static_cast<T>(isotropic_share_[std::size_t(i)]));
            BlockSums sums(*this, i, unit, nullptr);
            for (long long z = 0; z < e.nz; ++z)
                for (long long y = 0; y < e.ny; ++y) sums.add_final(y, z, row.data());
            sums.flush();
        }
        isotropic_transfer_ = std::move(unit.transfer);
        for (std::size_t cell = 0; cell < grid_.size(); ++cell)
            for (int k = 0; k < scene::CoarseGrid::neighbours; ++k)
                isotropic_transfer_[cell * scene::CoarseGrid::neighbours + std::size_t(k)] /= cell_sites_[cell];
    }

    /// The coarse cells' edge where the caller leaves it to the medium: 8 sites, or 4 where 8 sites
    /// of the densest medium span more than 3 diffusion lengths (8 / (3 D), D the Green-Kubo
    /// coefficient at that density). Cells thicker than that let the isotropic corrections of the
    /// balance overshoot their own scale (docs/solvers.md); smaller ones cost more coarse solves.
    static int coarse_cells_for(const DiffusionByDensity& diffusion, const StepDensity& density, const Extents& e) {
        double largest = 1.0;
        if constexpr (!std::is_same_v<StepDensity, UniformDensity>) {
            largest = 0.0;
            const long long sites = static_cast<long long>(e.sites());
#pragma omp parallel for reduction(max : largest) schedule(static)
            for (long long s = 0; s < sites; ++s) largest = std::max(largest, double(density[std::size_t(s)]));
        }
        const double d = diffusion(largest);
        return std::isfinite(d) && 8.0 / (3.0 * d) > 3.0 ? 4 : 8;
    }

    void count_diffusion_scale(const DiffusionByDensity& diffusion) {
        const Extents e = lattice_.extents();
        const long long b = grid_.block;
        std::vector<double> density(grid_.size(), 0.0);
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) {
                    double rho = 1.0;
                    if constexpr (!std::is_same_v<StepDensity, UniformDensity>) rho = double(density_[e.site(x, y, z)]);
                    density[cell_of_row(y, z) + std::size_t(x / b)] += rho;
                }
        // D by density on a table (one Green-Kubo solve per entry), read by each cell's mean density.
        double largest = 0.0;
        empty_cell_.assign(grid_.size(), 0);
        for (std::size_t cell = 0; cell < grid_.size(); ++cell) {
            empty_cell_[cell] = !(density[cell] > 0.0);
            density[cell] /= cell_sites_[cell];
            largest = std::max(largest, density[cell]);
        }
        constexpr int entries = 64;
        std::array<double, entries + 1> table{};
        for (int k = 0; k <= entries; ++k) table[std::size_t(k)] = diffusion(largest * k / entries);
        diffusion_scale_.assign(grid_.size(), 1.0);
        // The hops' own diffusion per axis, b^2 / (2 A) sum_slots t |offset|^2 over the A axes light
        // crosses (the slab's x and y, one periodic site each, it does not).
        int axes = 0;
        for (int a = 0; a < 3; ++a) axes += lattice_.boundaries().is_periodic(a) && e[a] == 1 ? 0 : 1;
        const double cap = 64.0;  // where light mostly streams: no diffusion, the hops' own rate times this
        for (std::size_t cell = 0; cell < grid_.size(); ++cell) {
            const double at = largest > 0.0 ? density[cell] / largest * entries : 0.0;
            const auto k = std::min<std::size_t>(entries - 1, std::size_t(at));
            const double w = at - double(k), d0 = table[k], d1 = table[k + 1];
            const double d = std::isfinite(d0) && std::isfinite(d1) ? d0 + w * (d1 - d0) : INFINITY;
            double spread = 0.0;  // sum_slots t |offset|^2
            for (int k = 0; k < scene::CoarseGrid::neighbours; ++k) {
                int o2 = 0;
                for (int a = 0; a < 3; ++a) o2 += scene::CoarseGrid::offset_of(k, a) * scene::CoarseGrid::offset_of(k, a);
                spread += double(o2) * isotropic_transfer_[cell * scene::CoarseGrid::neighbours + std::size_t(k)];
            }
            const double scale = spread > 0.0 ? 2.0 * axes * d / (double(b * b) * spread) : cap;
            diffusion_scale_[cell] = std::clamp(std::isfinite(scale) ? scale : cap, 1e-3, cap);
        }
    }

    /// Direction i's light added up over the rows of one plane and block of rows: row by row into
    /// per-x sums (vector adds), by where a step moves the row in y, then per coarse cell once a
    /// block: the light of each cell and where one step moves it (`into`), and the step's values
    /// before the sweep (`stepped`).
    class BlockSums {
    public:
        BlockSums(const SweepCore& sweeper, int i, scene::CoarseBalance& into, std::vector<double>* stepped)
            : s_(sweeper), c_(sweeper.effective_[std::size_t(i)]), e_(sweeper.lattice_.extents()), into_(into),
              stepped_(stepped) {
            for (auto& v : sums_) v.assign(std::size_t(e_.nx), T(0));
            if (stepped_) before_.assign(std::size_t(e_.nx), T(0));
        }
        BlockSums(const BlockSums&) = delete;
        BlockSums& operator=(const BlockSums&) = delete;

        /// Row (y, z)'s values as the step left them.
        void add_stepped(long long y, long long z, const T* fi) {
            if (!stepped_) return;
            move_to(y, z);
            add(before_.data(), fi);
            any_before_ = true;
        }
        /// Row (y, z)'s final values.
        void add_final(long long y, long long z, const T* fi) {
            move_to(y, z);
            const long long ty = y + c_[1];
            const int kind = ty < 0 || ty >= e_.ny ? out : int(ty / s_.grid_.block - y / s_.grid_.block) + 1;
            add(sums_[std::size_t(kind)].data(), fi);
            used_[std::size_t(kind)] = true;
        }
        /// Adds up the last block.
        void flush() {
            if (z_ < 0) return;
            const long long b = s_.grid_.block, cells_x = s_.grid_.cells.nx;
            const std::size_t cell_row = s_.cell_of_row(block_y_ * b, z_);
            const long long tz = z_ + c_[2];
            const bool leaves_z = tz < 0 || tz >= e_.nz;
            const int oz = leaves_z ? 0 : int(tz / b - z_ / b);
            for (int kind = 0; kind < kinds; ++kind) {
                if (!used_[std::size_t(kind)]) continue;
                T* sum = sums_[std::size_t(kind)].data();
                const bool leaves = leaves_z || kind == out;
                for (long long cx = 0; cx < cells_x; ++cx) {
                    const std::size_t cell = cell_row + std::size_t(cx);
                    const long long x0 = cx * b, x1 = std::min(e_.nx, x0 + b);
                    const double total = cell_total(sum, x0, x1);
                    into_.mass[cell] += total;
                    if (leaves) continue;
                    double* u = into_.transfer.data() + cell * scene::CoarseGrid::neighbours;
                    const int oy = kind - 1;
                    if (c_[0] == 0) {
                        u[scene::CoarseGrid::offset_slot(0, oy, oz)] += total;
                    } else {
                        const long long edge = c_[0] > 0 ? x1 - 1 : x0;  // the site that crosses in x
                        const double crossing = double(sum[edge]);
                        u[scene::CoarseGrid::offset_slot(0, oy, oz)] += total - crossing;
                        const long long tx = edge + c_[0];
                        if (tx >= 0 && tx < e_.nx) u[scene::CoarseGrid::offset_slot(c_[0], oy, oz)] += crossing;
                    }
                }
                std::fill_n(sum, e_.nx, T(0));
                used_[std::size_t(kind)] = false;
            }
            if (any_before_) {
                for (long long cx = 0; cx < cells_x; ++cx)
                    (*stepped_)[cell_row + std::size_t(cx)] +=
                        cell_total(before_.data(), cx * b, std::min(e_.nx, (cx + 1) * b));
                std::fill(before_.begin(), before_.end(), T(0));
                any_before_ = false;
            }
        }

    private:
        static constexpr int kinds = 4, out = 3;  // moved to y offset -1, 0, +1; out of the lattice

        void move_to(long long y, long long z) {
            const long long block_y = y / s_.grid_.block;
            if (z == z_ && block_y == block_y_) return;
            flush();
            z_ = z;
            block_y_ = block_y;
        }
        static double cell_total(const T* sum, long long x0, long long x1) {
            double total = 0.0;
            for (long long x = x0; x < x1; ++x) total += double(sum[x]);
            return total;
        }
        void add(T* sum, const T* fi) const {
            const long long nx = e_.nx;
#pragma omp simd
            for (long long x = 0; x < nx; ++x) sum[x] += fi[x];
        }

        const SweepCore& s_;
        const std::array<int, 3>& c_;
        const Extents e_;
        scene::CoarseBalance& into_;
        std::vector<double>* stepped_;
        std::array<std::vector<T>, kinds> sums_;
        std::array<bool, kinds> used_{};
        std::vector<T> before_;
        bool any_before_ = false;
        long long z_ = -1, block_y_ = -1;
    };

    /// f_i(x) += d(x) (new_i(x - c_x) - old_i(x - c_x)) over the row, from the upstream row's values.
    static void correct_row(T* fi, const T* d, const T* upstream_new, const T* upstream_old, int cx, long long nx) {
        const long long x0 = std::max<long long>(0, cx), x1 = std::min<long long>(nx, nx + cx);
#pragma omp simd
        for (long long x = x0; x < x1; ++x) fi[x] += d[x] * (upstream_new[x - cx] - upstream_old[x - cx]);
    }

    /// Sweeps direction i through the lattice in upwind order, adding its step values and its
    /// final values to a thread's accumulators.
    void sweep_direction(int i, scene::CoarseBalance& balance, std::vector<double>* stepped) {
        const Extents e = lattice_.extents();
        BlockSums sums(*this, i, balance, stepped);
        const auto& map = lattice_.mapping();
        T* f = lattice_.populations().data();
        const T* old = lattice_.next_populations().data();
        const auto& c = effective_[std::size_t(i)];
        const Buffer<T>& diagonal = diagonal_[std::size_t(class_of(i))];
        auto row_of = [&](long long y, long long z) { return std::size_t(z * e.ny + y); };
        auto at = [&](std::size_t row) { return f + map.index(row, 0, i); };
        auto at_old = [&](std::size_t row) { return old + map.index(row, 0, i); };
        // One row: its step values counted, corrected from the upstream row (none outside: the
        // inflow there is the same before and after), its final values counted.
        auto row_pass = [&](long long y, long long z, long long yu, long long zu) {
            const std::size_t row = row_of(y, z);
            T* fi = at(row);
            sums.add_stepped(y, z, fi);
            if (yu >= 0 && yu < e.ny && zu >= 0 && zu < e.nz)
                correct_row(fi, diagonal.data() + row * std::size_t(e.nx), at(row_of(yu, zu)), at_old(row_of(yu, zu)),
                            c[0], e.nx);
            sums.add_final(y, z, fi);
        };
        if (c[2] != 0) {  // plane by plane from the upstream face
            for (long long k = 0; k < e.nz; ++k) {
                const long long z = c[2] > 0 ? k : e.nz - 1 - k;
                for (long long y = 0; y < e.ny; ++y) row_pass(y, z, y - c[1], z - c[2]);
            }
        } else if (c[1] != 0) {  // row by row
            for (long long z = 0; z < e.nz; ++z)
                for (long long k = 0; k < e.ny; ++k) {
                    const long long y = c[1] > 0 ? k : e.ny - 1 - k;
                    row_pass(y, z, y - c[1], z);
                }
        } else {  // along each row, or at the site
            for (long long z = 0; z < e.nz; ++z)
                for (long long y = 0; y < e.ny; ++y) {
                    const std::size_t row = row_of(y, z);
                    T* fi = at(row);
                    sums.add_stepped(y, z, fi);
                    const T* fo = at_old(row);
                    const T* di = diagonal.data() + row * std::size_t(e.nx);
                    if (c[0] > 0) {
                        for (long long x = 1; x < e.nx; ++x) fi[x] += di[x] * (fi[x - 1] - fo[x - 1]);
                    } else if (c[0] < 0) {
                        for (long long x = e.nx - 2; x >= 0; --x) fi[x] += di[x] * (fi[x + 1] - fo[x + 1]);
                    } else {
                        for (long long x = 0; x < e.nx; ++x) {
                            const T keep = T(1) - di[x];  // what leaves the direction at the site
                            if (keep > T(1e-6)) fi[x] = (fi[x] - di[x] * fo[x]) / keep;
                        }
                    }
                    sums.add_final(y, z, fi);
                }
        }
        sums.flush();
    }

    /// Every direction swept on its own (they are independent): the directions in parallel, each
    /// thread adding up into its own balance, summed after.
    void sweep(std::vector<double>* stepped_mass) {
        const Extents e = lattice_.extents();
        const int threads = parallel_rows(e) ? max_threads() : 1;
        if (int(thread_balance_.size()) < threads) {
            thread_balance_.resize(std::size_t(threads));
            thread_stepped_.resize(std::size_t(threads));
        }
        for (int t = 0; t < threads; ++t) {
            thread_balance_[std::size_t(t)].reset(grid_);
            if (stepped_mass) thread_stepped_[std::size_t(t)].assign(grid_.size(), 0.0);
        }
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
        for (int i = first; i < q; ++i) {
            const auto t = std::size_t(thread_index());
            sweep_direction(i, thread_balance_[t], stepped_mass ? &thread_stepped_[t] : nullptr);
        }
        balance_ = std::move(thread_balance_[0]);
        for (int t = 1; t < threads; ++t) {
            const auto& other = thread_balance_[std::size_t(t)];
            for (std::size_t k = 0; k < balance_.mass.size(); ++k) balance_.mass[k] += other.mass[k];
            for (std::size_t k = 0; k < balance_.transfer.size(); ++k) balance_.transfer[k] += other.transfer[k];
        }
        if (stepped_mass) {
            *stepped_mass = thread_stepped_[0];
            for (int t = 1; t < threads; ++t)
                for (std::size_t k = 0; k < stepped_mass->size(); ++k)
                    (*stepped_mass)[k] += thread_stepped_[std::size_t(t)][k];
        }
    }

    static int max_threads() {
#ifdef _OPENMP
        return omp_get_max_threads();
#else
        return 1;
#endif
    }
    static int thread_index() {
#ifdef _OPENMP
        return omp_get_thread_num();
#else
        return 0;
#endif
    }

    lattice_type lattice_;
    std::optional<Source> source_;
    StepDensity density_;
    scene::CoarseGrid grid_;
    Weights weights_;
    std::array<Buffer<T>, classes> diagonal_;  // Lambda_ii per site, by class of direction
    std::array<std::array<int, 3>, q> effective_{};
    std::vector<double> inflow_cell_, source_cell_, cell_sites_, isotropic_transfer_;
    std::array<double, q> isotropic_share_{};
    std::vector<double> diffusion_scale_;
    std::vector<char> empty_cell_;
    scene::CoarseBalance balance_;
    std::vector<scene::CoarseBalance> thread_balance_;
    std::vector<std::vector<double>> thread_stepped_;
};

/// A lattice of descriptor D solved by sweeps, storing T (float or double), with SIMD batches of
/// Exec in its steps: a SweepCore and what is the collision's own, its steps and Lambda_ii.
template <Descriptor D, class C, class Density, class Exec = simd, PopulationType T = float>
class Sweeper final : public SweepCore<D, sweep_step_density<Density>, T, first_direction<C>> {
    using Core = SweepCore<D, sweep_step_density<Density>, T, first_direction<C>>;

public:
    static constexpr int q = D::q;
    static constexpr int first = first_direction<C>;

    Sweeper(const Extents& extents, const Boundaries& boundaries, const C& collision, const Density& density,
            std::span<const double> inflow, const Source* source, int block)
        : Sweeper(extents, boundaries, collision, density, inflow, source, block,
                  [&collision](double rho) { return chain_diffusion_at(collision, rho); }) {}
    /// `diffusion`: chain_diffusion_at of `collision`, used while constructing only.
    Sweeper(const Extents& extents, const Boundaries& boundaries, const C& collision, const Density& density,
            std::span<const double> inflow, const Source* source, int block, const DiffusionByDensity& diffusion)
        : Core(extents, boundaries, density, inflow, source, block, diffusion,
               typename Core::Weights{sky_weights<C>, fluence_weights<C>}),
          collision_(collision) {
        keep_diagonal(CollisionDiagonal<C>(collision));
    }

    void iterate(std::vector<double>* stepped_mass) override {
        stream_collide<Exec>(this->lattice_, collision_, this->density_);
        this->sweep(stepped_mass);
    }

private:
    using V = typename Exec::template value<T>;
    using Core::classes;
    using Core::class_of;

    /// Lambda_ii per site for each class of direction, after checking that the collision's
    /// diagonal is one value per class.
    void keep_diagonal(const CollisionDiagonal<C>& diagonal) {
        std::array<int, classes> representative{};
        representative.fill(-1);
        for (int i = first; i < q; ++i)
            if (representative[std::size_t(class_of(i))] < 0) representative[std::size_t(class_of(i))] = i;
        for (double rho : {0.37, 1.0}) {
            const auto d = diagonal(rho);
            for (int i = first; i < q; ++i) {
                const double r = d[std::size_t(representative[std::size_t(class_of(i))])];
                if (std::abs(d[std::size_t(i)] - r) > 1e-9 * std::max(1.0, std::abs(r)))
                    throw std::logic_error("sweeps need Lambda_ii alike within a class of directions: direction " +
                                           std::to_string(i) + " differs");
            }
        }
        const Extents e = this->lattice_.extents();
        const std::size_t sites = e.sites();
        auto& kept = this->diagonal_;
        for (int k = 0; k < classes; ++k)
            if (representative[std::size_t(k)] >= 0) kept[std::size_t(k)].resize(sites);
        constexpr int W = lanes<V>;
        const long long rows = e.ny * e.nz;
        const auto& density = this->density_;
#pragma omp parallel for schedule(static) if (parallel_rows(e))
        for (long long r = 0; r < rows; ++r) {
            const std::size_t row_site = std::size_t(r * e.nx);
            for (long long x0 = 0; x0 < e.nx; x0 += W) {
                const int valid = static_cast<int>(std::min<long long>(W, e.nx - x0));
                const auto d = diagonal(density_lanes<V>(density, row_site + std::size_t(x0), valid));
                alignas(64) std::array<T, W> lane;
                for (int k = 0; k < classes; ++k) {
                    const int i = representative[std::size_t(k)];
                    if (i < 0) continue;
                    if constexpr (W == 1) lane[0] = d[std::size_t(i)];
                    else d[std::size_t(i)].store_aligned(lane.data());
                    std::copy_n(lane.begin(), valid, kept[std::size_t(k)].begin() + std::ptrdiff_t(row_site + x0));
                }
            }
        }
    }

    C collision_;
};

}  // namespace lbl::cpu
