#pragma once
// A scene kernel from its key, on any backend: the key's descriptor and
// collision type, built from a medium, with the scene's density, running on
// the backend's steppers. A translation unit made by lbl_add_kernels
// instantiates make_kernel<key> for one key; header_only_kernels() instantiates
// all of a backend's in the including file instead.
#include <cmath>
#include <concepts>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "lbl/collision/collision.hpp"
#include "lbl/collision/physical.hpp"
#include "lbl/collision/seed_anisotropic.hpp"
#include "lbl/collision/seed_isotropic.hpp"
#include "lbl/collision/uncollided.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/descriptor/d3q27.hpp"
#include "lbl/layout/block_mask.hpp"
#include "lbl/scene/kernel.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::scene {

/// The key's collision for a medium (per step for the seed's model, per length and the scene's
/// voxel size for the physical one).
template <KernelKey K>
auto make_collision(const Scene& scene, const Medium& m) {
    using D = typename descriptor_of<K.lattice>::type;
    using A = std::conditional_t<K.rest == RestKind::rest, collision::absorbing, collision::non_absorbing>;
    if constexpr (K.collision == CollisionKind::seed_isotropic) {
        return collision::SeedIsotropic<D, A>(m.coefficients());
    } else if constexpr (K.collision == CollisionKind::seed_henyey_greenstein) {
        return collision::SeedAnisotropic<D, phase::HenyeyGreenstein, A>(m.coefficients(),
                                                                         phase::HenyeyGreenstein(m.g));
    } else if constexpr (K.collision == CollisionKind::seed_uncollided) {
        static_assert(K.rest == RestKind::norest, "the uncollided light has no rest direction");
        return collision::Uncollided<D>(m.coefficients());
    } else {
        static_assert(K.rest == RestKind::norest, "the physical model removes absorbed light: no rest direction");
        const PhysicalCoefficients c{m.sigma_s, m.sigma_a, scene.voxel_size};
        if constexpr (K.collision == CollisionKind::physical_isotropic)
            return collision::Physical<phase::Isotropic, D>(c);
        else return collision::Physical<phase::HenyeyGreenstein, D>(c, phase::HenyeyGreenstein(m.g));
    }
}

template <KernelKey K>
using collision_of = decltype(make_collision<K>(std::declval<const Scene&>(), std::declval<const Medium&>()));

/// The density a key's kernel reads: the field, or the field with its empty-block mask.
template <DensityKind K>
using density_type = std::conditional_t<K == DensityKind::masked, SparseDensity<float>, DensityField<float>>;

/// A backend of scene kernels: made from a Device, it makes steppers for a collision, a density
/// and an inflow. (backend_for<kind> names it: backend/cpu/scene_backend.hpp, backend/gl/scene_backend.hpp.)
template <class B>
concept Backend = std::constructible_from<B, const Device&> &&
    requires(const B& b, const Scene& s, const collision::Physical<phase::Isotropic, D3Q19>& c,
             const density_type<B::density>& d, std::span<const double> inflow, const Source* source) {
    { B::kind } -> std::convertible_to<BackendKind>;
    { B::density } -> std::convertible_to<DensityKind>;
    { b.make_stepper(s, c, d, inflow, source, Storage::float32) } -> std::same_as<std::unique_ptr<SceneStepper>>;
};

template <KernelKey K>
class CompiledKernel final : public SceneKernel {
public:
    using backend_type = typename backend_for<K.backend>::type;
    static_assert(Backend<backend_type>);
    static_assert(backend_type::density == K.density, "the backend takes another density kind");
    using collision_type = collision_of<K>;
    using descriptor = typename collision_type::descriptor;

    CompiledKernel(const Scene& scene, const Medium& medium, const Device& device)
        : scene_(&scene), collision_(make_collision<K>(scene, medium)), backend_(device) {
        if (scene.density) {
            field_ = &*scene.density;
        } else {  // homogeneous: a field of ones (no kernel without a density buffer measured faster)
            ones_.emplace(scene.extents, std::vector<float>(scene.extents.sites(), 1.0f));
            field_ = &*ones_;
        }
        if constexpr (K.density == DensityKind::masked) sparse_.emplace(*field_);
    }

    [[nodiscard]] KernelKey key() const override { return K; }

    [[nodiscard]] std::string name() const override {
        std::string s = kernel_name(K);
        s += scene_->density ? ", density field" : ", homogeneous";
        const bool seed_scattering = K.collision == CollisionKind::seed_isotropic ||
                                     K.collision == CollisionKind::seed_henyey_greenstein;
        if (seed_scattering && K.rest == RestKind::norest) s += ", no absorption";
        if constexpr (K.density == DensityKind::masked)
            if (sparse_->mask().empty_blocks() > 0)
                s += ", empty blocks skipped (" + std::to_string(std::lround(100 * sparse_->mask().empty_fraction())) +
                     "% of blocks)";
        return s;
    }

    [[nodiscard]] LatticeInfo lattice() const override {
        const auto& v = velocities3<descriptor>;
        const auto& w = phase::ordinate_weights<descriptor>;
        return {descriptor::name, descriptor::d, descriptor::q, {v.begin(), v.end()}, {w.begin(), w.end()}};
    }

    [[nodiscard]] std::vector<double> inflow(const Sun& sun, double sky) const override {
        const auto f = sun_and_sky_inflow<descriptor>(sun, sky, sky_weights<collision_type>);
        return {f.begin(), f.end()};
    }

    [[nodiscard]] Eigen::MatrixXd update_matrix(double density) const override {
        return lambda_at_density(collision_, density);
    }

    [[nodiscard]] std::unique_ptr<SceneStepper> stepper(std::span<const double> inflow, const Source* source,
                                                        Storage storage) const override {
        if (inflow.size() != std::size_t(descriptor::q))
            throw std::invalid_argument("inflow for " + std::to_string(inflow.size()) + " directions; " +
                                        std::string(descriptor::name) + " has " + std::to_string(descriptor::q));
        if constexpr (K.density == DensityKind::masked)
            return backend_.make_stepper(*scene_, collision_, *sparse_, inflow, source, storage);
        else return backend_.make_stepper(*scene_, collision_, *field_, inflow, source, storage);
    }

    [[nodiscard]] std::unique_ptr<SceneSweeper> sweeper(std::span<const double> inflow, const Source* source,
                                                        int block) const override {
        if constexpr (requires { backend_.make_sweeper(*scene_, collision_, *field_, inflow, source, block); }) {
            if constexpr (K.density == DensityKind::masked)
                return backend_.make_sweeper(*scene_, collision_, *sparse_, inflow, source, block);
            else return backend_.make_sweeper(*scene_, collision_, *field_, inflow, source, block);
        } else {
            throw std::invalid_argument("the sweep solver runs on the CPU backend; " + std::string(token(K.backend)) +
                                        " kernels step in time (--solver step)");
        }
    }

private:
    const Scene* scene_;
    collision_type collision_;
    backend_type backend_;
    std::optional<DensityField<float>> ones_;
    const DensityField<float>* field_ = nullptr;
    std::optional<SparseDensity<float>> sparse_;
};

template <KernelKey K>
std::unique_ptr<SceneKernel> make_kernel(const Scene& scene, const Medium& medium, const Device& device) {
    return std::make_unique<CompiledKernel<K>>(scene, medium, device);
}

}  // namespace lbl::scene

// What the files of lbl_add_kernels (cmake/lblKernels.cmake) instantiate, from a kernel_list.inc
// line's tokens (K...) or a lattice's; `prefix` is empty, or extern to leave it to another file.
#define LBL_MAKE_KERNEL(prefix, ...)                                                                               \
    prefix template std::unique_ptr<lbl::scene::SceneKernel> lbl::scene::make_kernel<LBL_KERNEL_KEY(__VA_ARGS__)>( \
        const lbl::scene::Scene&, const lbl::scene::Medium&, const lbl::scene::Device&);
#define LBL_KERNEL_ENTRY(...) \
    lbl::scene::KernelEntry { LBL_KERNEL_KEY(__VA_ARGS__), &lbl::scene::make_kernel<LBL_KERNEL_KEY(__VA_ARGS__)> }
/// The sun's split over a lattice's velocities, compiled once in the table's file.
#define LBL_SUN_SPLIT(prefix, lattice)                                                                      \
    prefix template lbl::scene::SunSplit<lbl::scene::descriptor_of<lbl::scene::LatticeKind::lattice>::type> \
    lbl::scene::split_sun<lbl::scene::descriptor_of<lbl::scene::LatticeKind::lattice>::type>(const lbl::scene::Sun&);
/// The collision and density types of a kernel's CPU steppers.
#define LBL_KERNEL_TYPES(backend, lattice, collision, rest, density)                      \
    lbl::scene::collision_of<LBL_KERNEL_KEY(backend, lattice, collision, rest, density)>, \
        lbl::scene::density_type<lbl::scene::DensityKind::density>
