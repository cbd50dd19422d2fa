#pragma once
// The GL backend for scene lighting: the generated compute step on storage
// buffers (stream_collide.hpp), its densities read back for the residual.
#include <array>
#include <type_traits>
#include <vector>

#include "lbl/backend/gl/stream_collide.hpp"
#include "lbl/scene/lighting.hpp"

namespace lbl::gl {

/// A GL solver as a scene::Stepper.
template <Layout L, Collision C>
class Stepper {
public:
    using D = typename C::descriptor;

    template <class Lat>
    Stepper(const Context& context, const C& collision, const Lat& lattice, const DensityField<float>* density)
        : host_(lattice.extents(), lattice.boundaries()), solver_(context, collision, lattice, density) {}

    void advance(long long steps) {
        for (long long done = 0; done < steps;) {
            const int n = static_cast<int>(std::min<long long>(steps - done, 1 << 20));
            solver_.step(n);
            done += n;
        }
    }
    void density(std::vector<float>& rho) {
        solver_.download(host_);
        host_.site_densities(rho);
    }
    void fluence(std::vector<float>& rho) {
        solver_.download(host_);
        host_.site_densities(rho, fluence_weights<C>);
    }
    [[nodiscard]] std::size_t sites() const { return host_.sites(); }
    [[nodiscard]] Extents extents() const { return host_.extents(); }

private:
    Lattice<D, L, float> host_;
    Solver<L, C> solver_;
};

/// GL lighting on a context (OSMesa or EGL); the shader declares a density buffer only for a density field
/// and skips the collision at sites of density 0 (the block mask of a SparseDensity is the CPU's).
struct LightingBackend {
    const Context* context;

    template <class C, class Density, class Run>
    decltype(auto) with_stepper(const scene::Scene& scene, const C& collision, const Density& density,
                                const std::array<double, scene::lighting_q>& inflow, Run&& run) const {
        Lattice<scene::LightingDescriptor, layout::SoA, float> lattice(scene.extents, Boundaries::open());
        for (int i = 0; i < scene::lighting_q; ++i) lattice.set_inflow(i, inflow[i]);
        const DensityField<float>* field = nullptr;
        if constexpr (std::is_same_v<Density, SparseDensity<float>>) field = &density.field();
        else if constexpr (!std::is_same_v<Density, UniformDensity>) field = &density;
        Stepper<layout::SoA, C> stepper(*context, collision, lattice, field);
        return run(stepper);
    }
    [[nodiscard]] static std::string name() { return "gl"; }
};

}  // namespace lbl::gl
