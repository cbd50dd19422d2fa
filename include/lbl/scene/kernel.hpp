#pragma once
// The scene's kernel, chosen at run time from one table.
//
// A scene kernel is one compiled combination of backend, lattice
// (descriptor), collision (model and phase), rest direction and density kind.
// choose_kernel() maps a scene to its key, leaving out what the scene does not
// need; kernel_list.inc lists every key lbl compiles; kernel_name() says what a
// key is. A program holds the kernels it was linked with in a KernelTable
// (made by the CMake function lbl_add_kernels, one translation unit per
// kernel, or by header_only_kernels() for header-only use); light_scene looks
// the key up there. Behind the key a kernel is reached through two small
// interfaces: SceneKernel (the collision and density of one scene: its inflow,
// update matrix and steppers) and SceneStepper (a running lattice).
#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "lbl/analysis/stability.hpp"
#include "lbl/core/buffer.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/isa.hpp"
#include "lbl/core/source.hpp"
#include "lbl/scene/coarse_balance.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/truncation.hpp"

namespace lbl::gl {
class Context;
}

namespace lbl::scene {

enum class BackendKind { cpu, gl };
enum class CollisionKind {
    seed_isotropic,          ///< eqs. (6)-(7)
    seed_henyey_greenstein,  ///< the seed's phase-scaled model
    seed_uncollided,         ///< the seed's sun light before its first interaction
    physical_isotropic,      ///< collision/physical.hpp (also its uncollided light: sigma_s = 0)
    physical_henyey_greenstein,
};
enum class RestKind { rest, norest };
enum class DensityKind {
    field,   ///< a density per site
    masked,  ///< a density per site and a mask of empty blocks, which only stream
};

/// One compiled kernel. Its tokens (kernel_id) name it in kernel_list.inc and lbl_add_kernels.
struct KernelKey {
    BackendKind backend = BackendKind::cpu;
    LatticeKind lattice = LatticeKind::d3q19;
    CollisionKind collision = CollisionKind::seed_isotropic;
    RestKind rest = RestKind::rest;
    DensityKind density = DensityKind::masked;

    friend constexpr bool operator==(const KernelKey&, const KernelKey&) = default;
};

inline constexpr std::string_view token(BackendKind b) { return b == BackendKind::cpu ? "cpu" : "gl"; }
inline constexpr std::string_view token(LatticeKind l) { return l == LatticeKind::d3q19 ? "d3q19" : "d3q27"; }
inline constexpr std::string_view token(CollisionKind c) {
    switch (c) {
        case CollisionKind::seed_isotropic: return "seed_isotropic";
        case CollisionKind::seed_henyey_greenstein: return "seed_henyey_greenstein";
        case CollisionKind::seed_uncollided: return "seed_uncollided";
        case CollisionKind::physical_isotropic: return "physical_isotropic";
        case CollisionKind::physical_henyey_greenstein: return "physical_henyey_greenstein";
    }
    return "?";
}
inline constexpr std::string_view token(RestKind r) { return r == RestKind::rest ? "rest" : "norest"; }
inline constexpr std::string_view token(DensityKind d) { return d == DensityKind::field ? "field" : "masked"; }

/// "cpu-d3q19-physical_isotropic-norest-masked": the name lbl_add_kernels takes.
inline std::string kernel_id(const KernelKey& k) {
    std::string id;
    for (std::string_view t :
         {token(k.backend), token(k.lattice), token(k.collision), token(k.rest), token(k.density)}) {
        if (!id.empty()) id.push_back('-');
        id.append(t);
    }
    return id;
}

/// The key of a kernel_list.inc line's tokens.
#define LBL_KERNEL_KEY(backend, lattice, collision, rest, density)                                                \
    lbl::scene::KernelKey {                                                                                       \
        lbl::scene::BackendKind::backend, lbl::scene::LatticeKind::lattice, lbl::scene::CollisionKind::collision, \
            lbl::scene::RestKind::rest, lbl::scene::DensityKind::density                                          \
    }

/// Every kernel lbl compiles (kernel_list.inc).
inline constexpr auto all_kernel_keys = std::to_array<KernelKey>({
#define LBL_KERNEL(...) LBL_KERNEL_KEY(__VA_ARGS__),
#include "lbl/scene/kernel_list.inc"
#undef LBL_KERNEL
});

/// The density kind a backend's kernels take: the CPU skips empty blocks; the GL shader skips sites
/// of density 0 instead.
inline constexpr DensityKind density_kind(BackendKind b) {
    return b == BackendKind::cpu ? DensityKind::masked : DensityKind::field;
}

/// Refuses a lattice the scene's model is not defined on: the seed's is D3Q19's (eqs. 6-7). D3Q19 is
/// the default: for the physical model D3Q27 is a few percent more accurate on forward-scattering
/// clouds and slabs, no better on the default cloud, at 1.4-1.8 times the time and 1.42 times the
/// memory (docs/validation.md).
inline void require_model_lattice(const Scene& scene) {
    if (scene.medium.model == Model::seed && scene.lattice != LatticeKind::d3q19)
        throw std::invalid_argument("the seed's model is defined on D3Q19 (eqs. 6-7); " +
                                    std::string(token(scene.lattice)) + " lights the physical model only");
}

/// The kernel that lights `scene` on `backend`: the model, the isotropic O(q) update unless the
/// lattice's phase (after truncation, truncation.hpp) is anisotropic, the rest direction only
/// where the seed's model absorbs.
inline KernelKey choose_kernel(const Scene& scene, BackendKind backend) {
    require_model_lattice(scene);
    const Medium m = lattice_medium(scene).medium;
    KernelKey k{backend, scene.lattice, CollisionKind::seed_isotropic, RestKind::norest, density_kind(backend)};
    if (m.model == Model::physical) {
        k.collision = m.isotropic() ? CollisionKind::physical_isotropic : CollisionKind::physical_henyey_greenstein;
        return k;
    }
    k.collision = m.isotropic() ? CollisionKind::seed_isotropic : CollisionKind::seed_henyey_greenstein;
    k.rest = m.sigma_a == 0.0 ? RestKind::norest : RestKind::rest;
    return k;
}

/// The medium the sun's uncollided light sees: every interaction removes it. The physical model
/// runs it as a non-scattering medium of the same extinction; the seed's has a collision of its own.
inline Medium uncollided_medium(const Medium& m) {
    if (m.model == Model::physical) return Medium{0.0, m.sigma_s + m.sigma_a, 0.0, Model::physical};
    return m;
}

/// The kernel of the sun's uncollided light.
inline KernelKey choose_uncollided_kernel(const Scene& scene, BackendKind backend) {
    require_model_lattice(scene);
    KernelKey k{backend, scene.lattice, CollisionKind::physical_isotropic, RestKind::norest, density_kind(backend)};
    if (scene.medium.model == Model::seed) k.collision = CollisionKind::seed_uncollided;
    return k;
}

/// What a key computes, e.g. "D3Q19 physical Henyey-Greenstein" (the rest is the made kernel's:
/// SceneKernel::name adds what its medium and density leave out).
inline std::string kernel_name(const KernelKey& k) {
    std::string s = k.lattice == LatticeKind::d3q19 ? "D3Q19" : "D3Q27";
    switch (k.collision) {
        case CollisionKind::seed_isotropic: s += " isotropic"; break;
        case CollisionKind::seed_henyey_greenstein: s += " Henyey-Greenstein"; break;
        case CollisionKind::seed_uncollided: s += " uncollided"; break;
        case CollisionKind::physical_isotropic: s += " physical isotropic"; break;
        case CollisionKind::physical_henyey_greenstein: s += " physical Henyey-Greenstein"; break;
    }
    return s;
}

/// What a halo exchange between the parts of a Domain needs of a running lattice
/// (domain_stepper.hpp): the steps taken, whether the populations are stored in place (the AA
/// pattern: after an odd count slot i holds what streamed in along i, after an even count slot
/// opp(i) holds f_i; streaming.hpp), and the stored slots of the sites of a plane normal to an
/// axis, read out or written back (slot by slot, the plane's sites in order within each).
class PlaneAccess {
public:
    virtual ~PlaneAccess() = default;
    [[nodiscard]] virtual long long steps_taken() const = 0;
    [[nodiscard]] virtual bool stored_in_place() const = 0;
    virtual void read_plane(int axis, long long plane, std::span<const int> slots, std::vector<float>& out) const = 0;
    virtual void write_plane(int axis, long long plane, std::span<const int> slots, std::span<const float> in) = 0;
};

/// A running lattice behind one interface for every kernel (a SteppingLattice, steady_state.hpp).
class SceneStepper {
public:
    virtual ~SceneStepper() = default;
    virtual void advance(long long steps) = 0;
    /// Population count per site, sum_i f_i (what the residual and the guard watch).
    virtual void density(std::vector<float>& rho) = 0;
    /// Light density per site as the renderer needs it.
    virtual void fluence(std::vector<float>& rho) = 0;
    /// The fluence by direction, site-major (out[s q + i]): per site, q values summing to its
    /// fluence; of `directions` only (n per site, in their order) where that is not empty.
    virtual void directional_fluence(Buffer<float>& out, std::span<const int> directions) = 0;
    [[nodiscard]] virtual std::size_t sites() const = 0;
    [[nodiscard]] virtual Extents extents() const = 0;
    /// Whether its stored populations are rounded stochastically (half storage): steady_state.hpp.
    [[nodiscard]] virtual bool rounds_stochastically() const { return false; }
    /// Its planes for a halo exchange between parts of a Domain, where its lattice can be one part
    /// (the CPU backend's float lattices); nullptr where it cannot.
    [[nodiscard]] virtual PlaneAccess* planes() { return nullptr; }
};

/// The descriptor of a kernel, at run time: what the generic analysis needs.
struct LatticeInfo {
    std::string_view name;
    int d = 3, q = 19;
    std::vector<std::array<int, 3>> velocities;
    std::vector<double> weights;  ///< quadrature weights of the directions on the sphere (0 at rest)

    /// |c_i|, the length of velocity i (0 at rest).
    [[nodiscard]] double speed(std::size_t i) const {
        const auto& c = velocities[i];
        return std::sqrt(double(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]));
    }
};

/// A kernel made for one scene and medium: its collision and density, ready to make steppers.
class SceneKernel {
public:
    virtual ~SceneKernel() = default;
    [[nodiscard]] virtual KernelKey key() const = 0;
    /// The kernel's name with what its density leaves out, e.g. "D3Q19 isotropic, density
    /// field, empty blocks skipped (86% of blocks)".
    [[nodiscard]] virtual std::string name() const = 0;
    [[nodiscard]] virtual LatticeInfo lattice() const = 0;
    /// Inflow per direction for a sun and an isotropic sky of radiance `sky` (sun.hpp).
    [[nodiscard]] virtual std::vector<double> inflow(const Sun& sun, double sky) const = 0;
    /// Lambda at a site of medium density `density` (for the stability analysis).
    [[nodiscard]] virtual Eigen::MatrixXd update_matrix(double density) const = 0;
    /// A new lattice of the scene's extents, open faces with `inflow`, all populations 0, and
    /// `source` (copied; nullptr: none) added at every site each step (core/source.hpp).
    /// `storage`: what the populations are kept in (half: the CPU kernels of the physical model).
    [[nodiscard]] virtual std::unique_ptr<SceneStepper> stepper(std::span<const double> inflow,
                                                                const Source* source = nullptr,
                                                                Storage storage = Storage::float32) const = 0;
    /// A lattice as stepper() makes it, to be solved by sweeps (scene/sweep_solver.hpp) on coarse
    /// cells of `block` sites (0: one cell, no acceleration); the CPU backend's (others throw
    /// std::invalid_argument).
    [[nodiscard]] virtual std::unique_ptr<SceneSweeper> sweeper(std::span<const double> inflow,
                                                                const Source* source, int block) const = 0;
};

/// Where a kernel runs: the CPU, or a GL context (OSMesa or EGL).
struct Device {
    BackendKind backend = BackendKind::cpu;
    const gl::Context* gl_context = nullptr;
    /// The CPU kernels' instruction set; none: LBL_ISA, else the widest this CPU runs (core/isa.hpp).
    std::optional<cpu::Isa> isa;

    static Device cpu(std::optional<cpu::Isa> isa = std::nullopt) { return {BackendKind::cpu, nullptr, isa}; }
    static Device gl(const gl::Context& context) { return {BackendKind::gl, &context, std::nullopt}; }
};

/// One entry of a kernel table: a key and how to make its kernel for a scene and a medium (the
/// scene's own, or uncollided_medium of it).
struct KernelEntry {
    KernelKey key;
    std::unique_ptr<SceneKernel> (*make)(const Scene&, const Medium&, const Device&);
};

/// The backend type of a kind (specialised in backend/cpu/scene_backend.hpp and
/// backend/gl/scene_backend.hpp).
template <BackendKind B>
struct backend_for;

/// The kernel of a key, defined in compiled_kernel.hpp; lbl_add_kernels instantiates each once.
template <KernelKey K>
std::unique_ptr<SceneKernel> make_kernel(const Scene& scene, const Medium& medium, const Device& device);

/// The von Neumann analysis of an update matrix (analysis::von_neumann_matrix), compiled where
/// the table is made: so a file that lights scenes does not compile Eigen's eigensolvers.
using StabilityAnalysis = analysis::StabilityReport (*)(const Eigen::MatrixXd& lambda,
                                                        std::span<const std::array<int, 3>> velocities, int d,
                                                        int samples);

/// The kernels a program has.
class KernelTable {
public:
    KernelTable() = default;
    /// cpu_isas: the instruction sets its CPU kernels are built for, the widest first (core/isa.hpp).
    KernelTable(StabilityAnalysis analysis, std::initializer_list<std::span<const KernelEntry>> parts,
                std::span<const cpu::Isa> cpu_isas)
        : analysis_(analysis), cpu_isas_(cpu_isas.begin(), cpu_isas.end()) {
        for (const auto& part : parts) add(part);
    }
    void add(std::span<const KernelEntry> entries) {
        for (const KernelEntry& e : entries)
            if (!contains(e.key)) entries_.push_back(e);
    }
    /// Adds the kernels of another table.
    void add(const KernelTable& other) {
        add(other.entries());
        if (!analysis_) analysis_ = other.analysis_;
        if (cpu_isas_.empty()) {
            cpu_isas_ = other.cpu_isas_;
        } else if (!other.cpu_isas_.empty()) {  // what every CPU kernel has
            std::erase_if(cpu_isas_, [&](cpu::Isa isa) {
                return std::find(other.cpu_isas_.begin(), other.cpu_isas_.end(), isa) == other.cpu_isas_.end();
            });
        }
    }
    /// The instruction set its CPU kernels run for a device: the device's, LBL_ISA's, or the widest
    /// this CPU runs (cpu::choose_isa; an error names what was asked and what there is).
    [[nodiscard]] cpu::Isa cpu_isa(const Device& device = Device::cpu()) const {
        return cpu::choose_isa(cpu_isas_, device.isa);
    }
    [[nodiscard]] std::span<const cpu::Isa> cpu_isas() const { return cpu_isas_; }
    [[nodiscard]] bool contains(const KernelKey& key) const {
        return std::any_of(entries_.begin(), entries_.end(), [&](const KernelEntry& e) { return e.key == key; });
    }
    [[nodiscard]] const KernelEntry& find(const KernelKey& key) const {
        for (const KernelEntry& e : entries_)
            if (e.key == key) return e;
        throw std::invalid_argument("this program has no kernel " + kernel_id(key) + " (" + kernel_name(key) + " on " +
                                    std::string(token(key.backend)) +
                                    "); list it in its lbl_add_kernels() or link the kernels of that backend");
    }
    [[nodiscard]] std::unique_ptr<SceneKernel> make(const KernelKey& key, const Scene& scene, const Medium& medium,
                                                    const Device& device) const {
        if (key.backend != device.backend)
            throw std::invalid_argument("kernel " + kernel_id(key) + " runs on " + std::string(token(key.backend)) +
                                        ", not on " + std::string(token(device.backend)));
        if (key.backend == BackendKind::gl && !device.gl_context)
            throw std::invalid_argument("a GL kernel needs a GL context");
        const KernelEntry& entry = find(key);
        if (key.backend == BackendKind::cpu) {
            Device chosen = device;
            chosen.isa = cpu_isa(device);
            return entry.make(scene, medium, chosen);
        }
        return entry.make(scene, medium, device);
    }
    /// The von Neumann analysis of a kernel at medium density `density` (8 wave numbers per axis).
    [[nodiscard]] analysis::StabilityReport stability(const SceneKernel& kernel, double density) const {
        if (!analysis_) throw std::logic_error("a kernel table without its stability analysis");
        const LatticeInfo info = kernel.lattice();
        return analysis_(kernel.update_matrix(density), info.velocities, info.d, 8);
    }
    [[nodiscard]] std::span<const KernelEntry> entries() const { return entries_; }

private:
    StabilityAnalysis analysis_ = nullptr;
    std::vector<cpu::Isa> cpu_isas_;
    std::vector<KernelEntry> entries_;
};

}  // namespace lbl::scene
