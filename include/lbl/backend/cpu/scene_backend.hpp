#pragma once
// The CPU backend of scene kernels: SoA, in-place streaming, float, SIMD
// batches over a row and OpenMP over rows (stream_collide.hpp), empty blocks
// of the density only streamed, a Source added where the lighting gives one.
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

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

/// A CPU lattice of a scene, open on every face, and its stepper.
template <Descriptor D, class C, class Density>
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
    Stepper<simd, lattice_type, C, SourcedDensity<Density>> stepper_;
};

struct SceneBackend {
    static constexpr scene::BackendKind kind = scene::BackendKind::cpu;
    static constexpr scene::DensityKind density = scene::DensityKind::masked;

    explicit SceneBackend(const scene::Device& /*device*/) {}

    template <Collision C, class Density>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const Density& density, std::span<const double> inflow,
                                                      const Source* source) const {
        return std::make_unique<SceneStepper<typename C::descriptor, C, Density>>(scene.extents, collision, density,
                                                                                  inflow, source);
    }
    [[nodiscard]] static std::string name() { return "cpu"; }
};

}  // namespace lbl::cpu

template <>
struct lbl::scene::backend_for<lbl::scene::BackendKind::cpu> {
    using type = lbl::cpu::SceneBackend;
};
