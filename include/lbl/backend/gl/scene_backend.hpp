#pragma once
// The GL backend of scene kernels: the generated compute step on storage
// buffers (stream_collide.hpp), its densities read back for the residual. The
// shader reads the density field and skips the collision at sites of density 0.
#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lbl/backend/gl/stream_collide.hpp"
#include "lbl/core/lattice.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::gl {

/// A GL solver as a scene stepper.
template <Layout L, Collision C>
class Stepper final : public scene::SceneStepper {
public:
    using D = typename C::descriptor;

    template <class Lat>
    Stepper(const Context& context, const C& collision, const Lat& lattice, const DensityField<float>* density)
        : host_(lattice.extents(), lattice.boundaries()), solver_(context, collision, lattice, density) {}

    void advance(long long steps) override {
        for (long long done = 0; done < steps;) {
            const int n = static_cast<int>(std::min<long long>(steps - done, 1 << 20));
            solver_.step(n);
            done += n;
        }
    }
    void density(std::vector<float>& rho) override {
        solver_.download(host_);
        host_.site_densities(rho);
    }
    void fluence(std::vector<float>& rho) override {
        solver_.download(host_);
        host_.site_densities(rho, fluence_weights<C>);
    }
    [[nodiscard]] std::size_t sites() const override { return host_.sites(); }
    [[nodiscard]] Extents extents() const override { return host_.extents(); }

private:
    Lattice<D, L, float> host_;
    Solver<L, C> solver_;
};

struct SceneBackend {
    static constexpr scene::BackendKind kind = scene::BackendKind::gl;
    static constexpr scene::DensityKind density = scene::DensityKind::field;

    explicit SceneBackend(const scene::Device& device) : context(device.gl_context) {
        if (!context) throw std::invalid_argument("the GL backend needs a GL context");
    }

    template <Collision C>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const DensityField<float>& density,
                                                      std::span<const double> inflow) const {
        using D = typename C::descriptor;
        Lattice<D, layout::SoA, float> lattice(scene.extents, Boundaries::open());
        for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[std::size_t(i)]);
        return std::make_unique<Stepper<layout::SoA, C>>(*context, collision, lattice, &density);
    }
    [[nodiscard]] static std::string name() { return "gl"; }

    const Context* context;
};

}  // namespace lbl::gl

template <>
struct lbl::scene::backend_for<lbl::scene::BackendKind::gl> {
    using type = lbl::gl::SceneBackend;
};
