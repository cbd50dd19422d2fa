#pragma once
// The GL backend of scene kernels: the generated compute step on storage
// buffers (stream_collide.hpp), its densities read back for the residual. The
// shader reads the density field and skips the collision at sites of density 0;
// with a Source it also reads the source's strength and adds its shares.
//
// A kernel's own part is its collision's generated site update (a string); the
// rest, program, buffers and read-back, depends on the descriptor only and is
// make_shader_stepper<D>, which lbl_add_kernels compiles once per descriptor
// (the GL runtime's inline code is slow to compile in every kernel's file).
#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lbl/backend/gl/stream_collide.hpp"
#include "lbl/core/source.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::gl {

/// What the GL step needs of a collision.
struct ShaderCollision {
    std::string collide;                  ///< glsl::collide_function(collision)
    int first_direction = 0;              ///< 1: the rest direction is left out
    std::vector<double> fluence_weights;  ///< the collision's fluence_weights
};

template <Collision C>
ShaderCollision shader_collision(const C& collision) {
    const auto& w = fluence_weights<C>;
    return {glsl::collide_function(collision), leaves_rest_out<C> ? 1 : 0, {w.begin(), w.end()}};
}

/// A GL solver as a scene stepper.
template <Layout L, Descriptor D>
class KernelStepper final : public scene::SceneStepper {
public:
    template <class Lat>
    KernelStepper(const Context& context, const ShaderCollision& c, const Lat& lattice,
                  const DensityField<float>* density, const Source* source)
        : host_(lattice.extents(), lattice.boundaries()),
          solver_(context,
                  glsl::stream_collide_shader<L, D>(
                      c.collide, c.first_direction, lattice.extents(), lattice.boundaries(), density != nullptr,
                      source ? std::span<const double>(source->share) : std::span<const double>()),
                  lattice, density, source ? &source->strength : nullptr) {
        std::copy_n(c.fluence_weights.begin(), D::q, fluence_weights_.begin());
    }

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
        host_.site_densities(rho, fluence_weights_);
    }
    void directional_fluence(Buffer<float>& out, std::span<const int> directions) override {
        solver_.download(host_);
        host_.site_directions(out, fluence_weights_, directions);
    }
    [[nodiscard]] std::size_t sites() const override { return host_.sites(); }
    [[nodiscard]] Extents extents() const override { return host_.extents(); }

private:
    Lattice<D, L, float> host_;
    ShaderSolver<L, D> solver_;
    std::array<double, D::q> fluence_weights_{};
};

/// A GL scene stepper: an open SoA lattice with `inflow`, the density field, the collision's shader.
template <Descriptor D>
std::unique_ptr<scene::SceneStepper> make_shader_stepper(const Context& context, const ShaderCollision& collision,
                                                         const Extents& extents, std::span<const double> inflow,
                                                         const DensityField<float>& density,
                                                         const Source* source) {
    if (collision.fluence_weights.size() != std::size_t(D::q) || inflow.size() != std::size_t(D::q))
        throw std::invalid_argument(std::string("a GL stepper on ") + std::string(D::name) + " needs " +
                                    std::to_string(D::q) + " weights and inflows");
    Lattice<D, layout::SoA, float> lattice(extents, Boundaries::open());
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[std::size_t(i)]);
    if (source) source->validate(extents.sites(), D::q);
    return std::make_unique<KernelStepper<layout::SoA, D>>(context, collision, lattice, &density, source);
}

struct SceneBackend {
    static constexpr scene::BackendKind kind = scene::BackendKind::gl;
    static constexpr scene::DensityKind density = scene::DensityKind::field;

    explicit SceneBackend(const scene::Device& device) : context(device.gl_context) {
        if (!context) throw std::invalid_argument("the GL backend needs a GL context");
    }

    template <Collision C>
    std::unique_ptr<scene::SceneStepper> make_stepper(const scene::Scene& scene, const C& collision,
                                                      const DensityField<float>& density,
                                                      std::span<const double> inflow, const Source* source,
                                                      scene::Storage storage) const {
        if (storage != scene::Storage::float32)
            throw std::invalid_argument("--storage half: the GL backend stores its populations in float");
        return make_shader_stepper<typename C::descriptor>(*context, shader_collision(collision), scene.extents, inflow,
                                                           density, source);
    }
    [[nodiscard]] static std::string name() { return "gl"; }

    const Context* context;
};

}  // namespace lbl::gl

template <>
struct lbl::scene::backend_for<lbl::scene::BackendKind::gl> {
    using type = lbl::gl::SceneBackend;
};

// The GL runtime of a lattice, compiled once for all its kernels (lbl_add_kernels).
#define LBL_GL_RUNTIME(prefix, lattice)                                                                         \
    prefix template std::unique_ptr<lbl::scene::SceneStepper>                                                   \
    lbl::gl::make_shader_stepper<lbl::scene::descriptor_of<lbl::scene::LatticeKind::lattice>::type>(            \
        const lbl::gl::Context&, const lbl::gl::ShaderCollision&, const lbl::Extents&, std::span<const double>, \
        const lbl::DensityField<float>&, const lbl::Source*);
