#pragma once
// The CPU backend of scene kernels: SoA, in-place streaming, float, SIMD
// batches over a row and OpenMP over rows (stream_collide.hpp), empty blocks
// of the density only streamed, a Source added where the lighting gives one.
//
// The SIMD width is the scene::Device's instruction set. A kernel library
// built with LBL_SIMD_ARCH=dispatch (LBL_CPU_DISPATCH=1 in its files) has the
// stepper of each kernel once per instruction set, each in a file built for
// it (isa_stepper.hpp); elsewhere the stepper is the including file's own.
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lbl/backend/cpu/isa.hpp"
#include "lbl/backend/cpu/stepper.hpp"
#include "lbl/core/block_mask.hpp"
#include "lbl/core/lattice.hpp"
#include "lbl/core/source.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::cpu {

/// The lattice of a CPU scene kernel on descriptor D.
template <Descriptor D>
using SceneLattice = Lattice<D, layout::SoA, float, streaming::in_place>;

/// A CPU lattice of a scene, open on every face, and its stepper (SIMD batches of Exec).
template <Descriptor D, class C, class Density, class Exec = simd>
class SceneStepper final : public scene::SceneStepper {
public:
    using lattice_type = SceneLattice<D>;

    SceneStepper(const Extents& extents, const C& collision, const Density& density, std::span<const double> inflow,
                 const Source* source)
        : lattice_(extents, Boundaries::open()),
          source_(source ? std::optional<Source>(*source) : std::nullopt),
          density_(density, source_ ? &*source_ : nullptr, D::q),
          stepper_(lattice_, collision, density_) {
        if (source_) source_->validate(extents.sites(), D::q);
        for (int i = 0; i < D::q; ++i) lattice_.set_inflow(i, inflow[std::size_t(i)]);
    }
    SceneStepper(const SceneStepper&) = delete;
    SceneStepper& operator=(const SceneStepper&) = delete;

    void advance(long long steps) override { stepper_.advance(steps); }
    void density(std::vector<float>& rho) override { stepper_.density(rho); }
    void fluence(std::vector<float>& rho) override { stepper_.fluence(rho); }
    void directional_fluence(std::vector<float>& out) override { stepper_.directional_fluence(out); }
    [[nodiscard]] std::size_t sites() const override { return stepper_.sites(); }
    [[nodiscard]] Extents extents() const override { return stepper_.extents(); }
    [[nodiscard]] lattice_type& lattice() { return lattice_; }

private:
    lattice_type lattice_;
    std::optional<Source> source_;
    SourcedDensity<Density> density_;
    Stepper<Exec, lattice_type, C, SourcedDensity<Density>> stepper_;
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

/// A new stepper running instruction set I: defined in isa_stepper.hpp, instantiated by
/// lbl_add_kernels in a file built for I.
template <Isa I, class C, class Density>
scene::SceneStepper* new_scene_stepper(const StepperRequest<C, Density>& request);

/// The CPU backend; `dispatch`: its steppers come from the files built per instruction set.
/// (A program takes its CPU kernels either from lbl_add_kernels or from header_only_kernels.)
template <bool dispatch>
struct BasicSceneBackend {
    static constexpr scene::BackendKind kind = scene::BackendKind::cpu;
    static constexpr scene::DensityKind density = scene::DensityKind::masked;

    /// The instruction sets the steppers of this file's kernels run.
    static constexpr std::span<const Isa> built() {
        if constexpr (dispatch) return x86_isas;
        else return std::span<const Isa>(&this_file_isa, 1);
    }

    explicit BasicSceneBackend(const scene::Device& device) : isa_(choose_isa(built(), device.isa)) {}

    template <Collision C, class Density>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const Density& density, std::span<const double> inflow,
                                                      const Source* source) const {
        if constexpr (dispatch) {
            const StepperRequest<C, Density> request{scene.extents, collision, density, inflow, source};
            switch (isa_) {
                case Isa::avx512: return std::unique_ptr<scene::SceneStepper>(new_scene_stepper<Isa::avx512>(request));
                case Isa::avx2: return std::unique_ptr<scene::SceneStepper>(new_scene_stepper<Isa::avx2>(request));
                case Isa::sse2: return std::unique_ptr<scene::SceneStepper>(new_scene_stepper<Isa::sse2>(request));
                case Isa::other: break;
            }
            throw std::logic_error("no CPU stepper for " + std::string(token(isa_)));
        } else {
            return std::make_unique<SceneStepper<typename C::descriptor, C, Density>>(scene.extents, collision,
                                                                                      density, inflow, source);
        }
    }
    [[nodiscard]] Isa isa() const { return isa_; }
    [[nodiscard]] std::string name() const { return "cpu " + std::string(token(isa_)); }

private:
    Isa isa_;
};

using SceneBackend = BasicSceneBackend<LBL_CPU_DISPATCH != 0>;

}  // namespace lbl::cpu

template <>
struct lbl::scene::backend_for<lbl::scene::BackendKind::cpu> {
    using type = lbl::cpu::SceneBackend;
};
