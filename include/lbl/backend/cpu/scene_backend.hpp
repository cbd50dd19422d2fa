#pragma once
// The CPU backend of scene kernels: SoA, in-place streaming, float, SIMD
// batches over a row and OpenMP over rows (stream_collide.hpp), empty blocks
// of the density only streamed, a Source added where the lighting gives one.
//
// The SIMD width is the scene::Device's instruction set. A kernel library
// built with LBL_SIMD_ARCH=dispatch (LBL_CPU_DISPATCH=1 in its files, built
// for baseline x86-64) has the SSE2 stepper of each kernel in its own file and
// the AVX2 and AVX-512 ones it was built for each in a file built for them
// (isa_stepper.hpp); elsewhere the stepper is the including file's own.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lbl/backend/cpu/stepper.hpp"
#include "lbl/backend/cpu/sweep.hpp"
#include "lbl/collision/physical.hpp"
#include "lbl/core/isa.hpp"
#include "lbl/core/source.hpp"
#include "lbl/layout/block_mask.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/scene/cpu_lattice.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::cpu {

/// The lattice of a CPU scene kernel on descriptor D, storing T.
template <Descriptor D, PopulationType T = float>
using SceneLattice = scene::CpuLattice<D, T>;

/// Whether a collision's CPU kernels can store half: the physical model's.
template <class C>
inline constexpr bool stores_half = false;
template <class Phase, Descriptor D>
inline constexpr bool stores_half<collision::Physical<Phase, D>> = true;

/// The scale a lattice storing T keeps its populations at: 1, except for half, whose 11 bits of
/// precision hold from 6.1e-5 to 65504. There the largest inflow and source strength (`peak`)
/// is put near 2^10, a power of two, so that scaling is exact and values 10^7 times smaller keep
/// their full precision; KernelStepper lowers it when the light grows past 2^13.
template <PopulationType T>
double storage_scale(double peak) {
    if constexpr (!std::is_same_v<T, half>) {
        return 1.0;
    } else {
        if (!(peak > 0.0) || !std::isfinite(peak)) return 1.0;
        return std::exp2(std::floor(std::log2(1024.0 / peak)));
    }
}

/// A CPU lattice of a scene storing T, open on every face, and its stepper (SIMD batches of Exec).
template <Descriptor D, class C, class Density, class Exec = simd, PopulationType T = float>
class KernelStepper final : public scene::SceneStepper {
public:
    using lattice_type = SceneLattice<D, T>;

    KernelStepper(const Extents& extents, const C& collision, const Density& density, std::span<const double> inflow,
                  const Source* source)
        : lattice_(extents, Boundaries::open()),
          source_(source ? std::optional<Source>(*source) : std::nullopt),
          scale_(storage_scale<T>(peak_of(inflow, source_ ? &*source_ : nullptr))),
          density_(density, source_ ? &*source_ : nullptr, D::q, scale_),
          stepper_(lattice_, collision, density_) {
        if (source_) source_->validate(extents.sites(), D::q);
        for (int i = 0; i < D::q; ++i) lattice_.set_inflow(i, inflow[std::size_t(i)] * scale_);
    }
    KernelStepper(const KernelStepper&) = delete;
    KernelStepper& operator=(const KernelStepper&) = delete;

    void advance(long long steps) override {
        if constexpr (std::is_same_v<T, half>) {
            // Half overflows at 65504: the range is checked every few steps (a read of the lattice,
            // 1/32 of the steps' traffic).
            for (long long done = 0; done < steps;) {
                const long long k = std::min<long long>(range_check_interval, steps - done);
                stepper_.advance(k);
                done += k;
                keep_in_range();
            }
        } else {
            stepper_.advance(steps);
        }
    }
    void density(std::vector<float>& rho) override {
        stepper_.density(rho);
        unscale(rho);
    }
    void fluence(std::vector<float>& rho) override {
        stepper_.fluence(rho);
        unscale(rho);
    }
    void directional_fluence(Buffer<float>& out, std::span<const int> directions) override {
        stepper_.directional_fluence(out, directions);
        unscale(out);
    }
    [[nodiscard]] std::size_t sites() const override { return stepper_.sites(); }
    [[nodiscard]] Extents extents() const override { return stepper_.extents(); }
    [[nodiscard]] bool rounds_stochastically() const override { return stepper_.rounds_stochastically(); }
    [[nodiscard]] scene::PlaneAccess* planes() override {
        // Half rescales each lattice on its own (keep_in_range): parts would disagree on the scale.
        if constexpr (std::is_same_v<T, float>) return &planes_;
        else return nullptr;
    }
    [[nodiscard]] lattice_type& lattice() { return lattice_; }
    /// Populations are kept at scale() times the light they carry.
    [[nodiscard]] double scale() const { return scale_; }

private:
    static constexpr long long range_check_interval = 32;

    /// The float lattice's planes, for a halo exchange between parts.
    class Planes final : public scene::PlaneAccess {
    public:
        explicit Planes(lattice_type& lattice) : lattice_(lattice) {}
        [[nodiscard]] long long steps_taken() const override { return lattice_.steps(); }
        [[nodiscard]] bool stored_in_place() const override { return lattice_type::in_place; }
        void read_plane(int axis, long long plane, std::span<const int> slots, std::vector<float>& out) const override {
            out.clear();
            for (const int k : slots)
                for_each_in_plane(lattice_.extents(), axis, plane,
                                  [&](std::size_t s) { out.push_back(float(lattice_.slot(s, k))); });
        }
        void write_plane(int axis, long long plane, std::span<const int> slots, std::span<const float> in) override {
            std::size_t n = 0;
            for (const int k : slots)
                for_each_in_plane(lattice_.extents(), axis, plane,
                                  [&](std::size_t s) { lattice_.slot(s, k) = T(in[n++]); });
        }

    private:
        lattice_type& lattice_;
    };
    static double peak_of(std::span<const double> inflow, const Source* source) {
        double peak = 0.0;
        for (double f : inflow) peak = std::max(peak, std::abs(f));
        if (source) {
            double share = 0.0, strength = 0.0;
            for (double s : source->share) share = std::max(share, s);
            for (float s : source->strength) strength = std::max(strength, double(std::abs(s)));
            peak = std::max(peak, share * strength);
        }
        return peak;
    }
    template <class A>
    void unscale(std::vector<float, A>& v) const {
        if (scale_ == 1.0) return;
        const float inverse = static_cast<float>(1.0 / scale_);  // a power of two: exact
        for (float& x : v) x *= inverse;
    }
    /// Halves the scale by 2^4 at a time while a population exceeds 2^13 (an eighth of half's range).
    void keep_in_range() {
        auto populations = lattice_.populations();
        float largest = 0.0f;
#pragma omp parallel for reduction(max : largest) schedule(static) if (populations.size() >= 65536)
        for (std::size_t k = 0; k < populations.size(); ++k) {
            const float v = populations[k];
            largest = std::max(largest, v < 0.0f ? -v : v);  // NaN stays out, as the guard reports it
        }
        if (!(largest > 8192.0f)) return;
        double factor = 1.0;
        while (largest * factor > 8192.0) factor /= 16.0;
        for (auto& v : populations) v = half(static_cast<float>(v) * static_cast<float>(factor));
        for (int i = 0; i < D::q; ++i) lattice_.set_inflow(i, static_cast<float>(lattice_.inflow()[i]) * factor);
        scale_ *= factor;
        density_.set_scale(scale_);
    }

    lattice_type lattice_;
    std::optional<Source> source_;
    double scale_;
    SourcedDensity<Density> density_;
    LatticeStepper<Exec, lattice_type, C, SourcedDensity<Density>> stepper_;
    Planes planes_{lattice_};
};

/// What a stepper is made of.
template <class C, class Density>
struct StepperRequest {
    const Extents& extents;
    const C& collision;
    const Density& density;
    std::span<const double> inflow;
    const Source* source;
};

/// A new stepper running instruction set I, storing T: defined in isa_stepper.hpp, instantiated
/// by lbl_add_kernels in a file built for I.
template <Isa I, class C, class Density, PopulationType T>
scene::SceneStepper* new_scene_stepper(const StepperRequest<C, Density>& request);

/// A new sweeper running instruction set I (backend/cpu/sweep.hpp), as new_scene_stepper.
template <Isa I, class C, class Density>
scene::SceneSweeper* new_scene_sweeper(const StepperRequest<C, Density>& request, int block,
                                       const DiffusionByDensity& diffusion);

/// The CPU backend; `dispatch`: its steppers come from the files built per instruction set.
/// (A program takes its CPU kernels either from lbl_add_kernels or from header_only_kernels.)
template <bool dispatch>
struct BasicSceneBackend {
    static constexpr scene::BackendKind kind = scene::BackendKind::cpu;
    static constexpr scene::DensityKind density = scene::DensityKind::masked;

    /// The instruction sets the steppers of this file's kernels run.
    static constexpr std::span<const Isa> built() {
        if constexpr (dispatch) return dispatch_isas;
        else return std::span<const Isa>(&this_file_isa, 1);
    }

    explicit BasicSceneBackend(const scene::Device& device) : isa_(choose_isa(built(), device.isa)) {}

    template <Collision C, class Density>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const Density& density, std::span<const double> inflow,
                                                      const Source* source, scene::Storage storage) const {
        if (storage == scene::Storage::float16) {
            if constexpr (stores_half<C>)
                return make_stepper<half>(scene, collision, density, inflow, source);
            else throw std::invalid_argument("--storage half: the physical model's kernels store half, not this one");
        }
        return make_stepper<float>(scene, collision, density, inflow, source);
    }
    template <Collision C, class Density>
    std::unique_ptr<scene::SceneSweeper> make_sweeper(const scene::Scene& scene, const C& collision,
                                                      const Density& density, std::span<const double> inflow,
                                                      const Source* source, int block) const {
        using D = typename C::descriptor;
        if constexpr (dispatch) {
            const StepperRequest<C, Density> request{scene.extents, collision, density, inflow, source};
            // Computed here, in the baseline's file, once for every instruction set's sweeper.
            const DiffusionByDensity diffusion = [&collision](double rho) { return chain_diffusion_at(collision, rho); };
            if (isa_ == Isa::sse2)  // the baseline this file is built for: its own
                return std::make_unique<Sweeper<D, C, Density, simd_on<xsimd::sse2>>>(
                    scene.extents, Boundaries::open(), collision, density, inflow, source, block, diffusion);
            if constexpr (dispatch_sweeper_isa != Isa::sse2)
                return std::unique_ptr<scene::SceneSweeper>(
                    new_scene_sweeper<dispatch_sweeper_isa, C, Density>(request, block, diffusion));
            throw std::logic_error("no CPU sweeper for " + std::string(token(isa_)));
        } else {
            return std::make_unique<Sweeper<D, C, Density, simd>>(scene.extents, Boundaries::open(), collision, density,
                                                                  inflow, source, block);
        }
    }
    [[nodiscard]] Isa isa() const { return isa_; }
    [[nodiscard]] std::string name() const { return "cpu " + std::string(token(isa_)); }

private:
    template <PopulationType T, Collision C, class Density>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const Density& density, std::span<const double> inflow,
                                                      const Source* source) const {
        if constexpr (dispatch) {
            const StepperRequest<C, Density> request{scene.extents, collision, density, inflow, source};
            if (isa_ == Isa::sse2)  // the baseline this file is built for: its own
                return std::make_unique<KernelStepper<typename C::descriptor, C, Density, simd_on<xsimd::sse2>, T>>(
                    scene.extents, collision, density, inflow, source);
            return wide_stepper<T>(request);
        } else {
            return std::make_unique<KernelStepper<typename C::descriptor, C, Density, simd, T>>(
                scene.extents, collision, density, inflow, source);
        }
    }

    /// The stepper of isa_, one of the wide sets built (dispatch_isas, widest first, sse2 last).
    template <PopulationType T, class C, class Density, std::size_t k = 0>
    std::unique_ptr<scene::SceneStepper> wide_stepper(const StepperRequest<C, Density>& request) const {
        if constexpr (k + 1 < dispatch_isas.size()) {
            if (isa_ == dispatch_isas[k])
                return std::unique_ptr<scene::SceneStepper>(
                    new_scene_stepper<dispatch_isas[k], C, Density, T>(request));
            return wide_stepper<T, C, Density, k + 1>(request);
        } else {
            throw std::logic_error("no CPU stepper for " + std::string(token(isa_)));
        }
    }

    Isa isa_;
};

using SceneBackend = BasicSceneBackend<LBL_CPU_DISPATCH != 0>;

}  // namespace lbl::cpu

template <>
struct lbl::scene::backend_for<lbl::scene::BackendKind::cpu> {
    using type = lbl::cpu::SceneBackend;
};
