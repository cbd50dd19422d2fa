// The generated GL step declares only what a scene uses, every variant
// compiles with glslang, and the pruned shaders compute what the CPU's pruned
// kernels compute.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/glslang_check.hpp>
#include <lbl/backend/gl/scene_backend.hpp>
#include <lbl/collision/uncollided.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

#include <cctype>
#include <optional>
#include <set>

#include "gl_helpers.hpp"
#include "helpers.hpp"

using lbl::test::osmesa_or_skip;

using namespace lbl;
using D = D3Q19;

namespace {

using Iso = collision::SeedIsotropic<D>;
using IsoPruned = collision::SeedIsotropic<D, collision::non_absorbing>;
using Hg = collision::SeedAnisotropic<D>;
using HgPruned = collision::SeedAnisotropic<D, phase::HenyeyGreenstein, collision::non_absorbing>;

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The distinct float literals of a GLSL text (numbers with a '.', not parts of names).
std::set<std::string> float_literals(const std::string& text) {
    std::set<std::string> out;
    for (std::size_t i = 0; i < text.size();) {
        const bool starts = std::isdigit(static_cast<unsigned char>(text[i])) &&
                            (i == 0 || !(std::isalnum(static_cast<unsigned char>(text[i - 1])) || text[i - 1] == '_'));
        if (!starts) {
            ++i;
            continue;
        }
        std::size_t j = i;
        while (j < text.size() && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '.' ||
                                   ((text[j] == '-' || text[j] == '+') && text[j - 1] == 'e')))
            ++j;
        const std::string token = text.substr(i, j - i);
        if (has(token, ".")) out.insert(token);
        i = j;
    }
    return out;
}

std::string collide_function(const std::string& shader) {
    const std::size_t begin = shader.find("void collide("), end = shader.find("void main()");
    return shader.substr(begin, end - begin);
}

/// A random density with empty blocks: the lower half of the lattice is 0.
DensityField<float> half_empty(Extents e, unsigned seed) {
    std::vector<float> v = test::random_density<float>(e, seed).values();
    for (long long z = 0; z < e.nz / 2; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) v[e.site(x, y, z)] = 0.0f;
    return DensityField<float>(e, std::move(v));
}

}  // namespace

TEST_CASE("the generated step declares only the buffers an isotropic homogeneous scene uses", "[gl][pruning]") {
    const Extents e{12, 10, 9};
    const std::string shader = glsl::stream_collide_shader<layout::SoA>(Iso({0.9, 0.1}), e, Boundaries::periodic(),
                                                                        false);
    CHECK_FALSE(has(shader, "Density"));
    CHECK_FALSE(has(shader, "density["));
    CHECK_FALSE(has(shader, "Inflow"));  // no face is open
    CHECK_FALSE(has(shader, "inflow["));
    CHECK_FALSE(has(shader, "uniform"));
    CHECK(has(shader, "const int FIRST = 0;"));
    // No phase table: the phase function of an anisotropic shader is its q x q coefficients
    // Omega_ij = sigma_s P_ij - delta_ij sigma_t, unrolled into collide() as literals, one fma per
    // moving pair (18 x 18 on D3Q19, and the rest column). The isotropic collide() holds only the
    // descriptor's weights and the medium's constants, and O(q) statements.
    const std::string iso = collide_function(shader);
    const std::string hg = collide_function(glsl::stream_collide_shader<layout::SoA>(
        Hg({0.9, 0.1}, phase::HenyeyGreenstein(0.8)), e, Boundaries::periodic(), false));
    INFO("isotropic literals: " << float_literals(iso).size() << ", HG literals: " << float_literals(hg).size());
    // fl(1/12), fl(1/24), sigma_s, sigma_t (folded where 1); HG's entries take one value per
    // pair of direction classes and cosine, 16 on D3Q19 at g = 0.8.
    CHECK(float_literals(iso).size() <= 4);
    CHECK(float_literals(hg).size() >= 12);
    CHECK(std::count(iso.begin(), iso.end(), '\n') < 20 * D::q);  // O(q), the compensated sums included
    CHECK(std::count(hg.begin(), hg.end(), '\n') > (D::q - 1) * (D::q - 1));
    CHECK_FALSE(has(hg, "const float"));  // literals inline, no table: none to leave out either

    // What is used is declared.
    const std::string open_field = glsl::stream_collide_shader<layout::SoA>(IsoPruned({0.9, 0.0}), e,
                                                                            Boundaries::open(), true);
    CHECK(has(open_field, "buffer Inflow"));
    CHECK(has(open_field, "buffer Density"));
    CHECK(has(open_field, "const int FIRST = 1;"));  // no absorption: the rest slot is left out
    CHECK_FALSE(has(collide_function(open_field), "f0"));
}

TEST_CASE("every generated step variant compiles with glslang", "[gl][pruning]") {
    const Extents e{12, 10, 9};
    Boundaries mixed = Boundaries::periodic();
    mixed.axis[2] = BoundaryKind::open;
    const phase::HenyeyGreenstein g(0.8);
    auto check_all = [&](const auto& collision) {
        for (const Boundaries& b : {Boundaries::periodic(), Boundaries::open(), mixed})
            for (bool with_density : {false, true}) {
                INFO("open faces " << glsl::has_open_face(b) << ", density " << with_density);
                CHECK_NOTHROW(glsl::check_with_glslang(
                    glsl::stream_collide_shader<layout::SoA>(collision, e, b, with_density), glsl::Stage::compute));
                CHECK_NOTHROW(glsl::check_with_glslang(
                    glsl::stream_collide_shader<layout::AoS>(collision, e, b, with_density), glsl::Stage::compute));
                CHECK_NOTHROW(glsl::check_with_glslang(
                    glsl::stream_collide_shader<layout::AoSoA<8>>(collision, e, b, with_density),
                    glsl::Stage::compute));
            }
    };
    check_all(Iso({0.9, 0.1}));
    check_all(IsoPruned({0.9, 0.0}));
    check_all(Hg({0.9, 0.1}, g));
    check_all(HgPruned({0.9, 0.0}, g));
    check_all(collision::Uncollided<D>({0.9, 0.1}));
}

namespace {

// 100 GL steps against 100 CPU steps of the CPU's pruned kernel (two buffers, block mask).
template <class C>
void check_pruned_steps_match_cpu(const gl::Context& context, const C& collision, Boundaries b, bool with_density) {
    const Extents e{20, 10, 9};
    Lattice<D, layout::SoA, float> cpu(e, b);
    test::fill_random(cpu, 41);
    if constexpr (leaves_rest_out<C>)
        for (std::size_t s = 0; s < e.sites(); ++s) cpu(s, 0) = 0.0f;
    for (int i = 0; i < D::q; ++i) cpu.set_inflow(i, i == 0 ? 0.0 : 0.02 * i);
    const DensityField<float> field = half_empty(e, 42);
    const SparseDensity<float> sparse(field);
    REQUIRE(sparse.mask().empty_fraction() >= 0.4);
    gl::Solver<layout::SoA, C> gpu(context, collision, cpu, with_density ? &field : nullptr);
    for (int t = 0; t < 100; ++t) {
        if (with_density) cpu::stream_collide(cpu, collision, sparse);
        else cpu::stream_collide(cpu, collision);
    }
    gpu.step(100);
    Lattice<D, layout::SoA, float> back(e, b);
    gpu.download(back);
    const double worst = test::largest_population_difference(cpu, back);
    INFO("open faces " << glsl::has_open_face(b) << ", density " << with_density << ": largest difference " << worst);
    CHECK(worst < 1e-5);
}

}  // namespace

TEST_CASE("pruned GL steps match the CPU's pruned kernels", "[gl][pruning]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    const phase::HenyeyGreenstein g(0.7);
    for (const Boundaries& b : {Boundaries::periodic(), Boundaries::open()})
        for (bool with_density : {false, true}) {
            check_pruned_steps_match_cpu(*context, IsoPruned({0.9, 0.0}), b, with_density);
            check_pruned_steps_match_cpu(*context, HgPruned({0.9, 0.0}, g), b, with_density);
        }
    check_pruned_steps_match_cpu(*context, Iso({0.9, 0.1}), Boundaries::periodic(), false);
    check_pruned_steps_match_cpu(*context, Hg({0.9, 0.1}, g), Boundaries::open(), true);
}

TEST_CASE("CPU and GL light a non-absorbing cloud with the pruned kernels alike", "[gl][pruning][scene]") {
    auto context = osmesa_or_skip();
    if (!context) return;
    scene::Scene sc;
    sc.extents = Extents{20, 20, 20};
    sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 1));
    sc.medium = scene::Medium{0.9, 0.0, 0.0};
    sc.sun = scene::Sun{{0.4, 0.3, -1}, 1};
    sc.sky = 0.05;
    scene::LightingSettings ls;
    ls.steady.tolerance = 1e-12;
    ls.steady.max_steps = 600;
    ls.steady.progress = 0;
    const auto cpu = scene::light_scene(sc, ls, kernels::lbl_kernels());
    const auto gpu = scene::light_scene(sc, ls, kernels::lbl_kernels(), scene::Device::gl(*context));
    CHECK(has(cpu.kernel, "no absorption, empty blocks skipped"));
    double l1 = 0, sum = 0;
    for (std::size_t s = 0; s < cpu.total.size(); ++s) {
        l1 += std::abs(double(cpu.total[s]) - gpu.total[s]);
        sum += cpu.total[s];
    }
    INFO(cpu.kernel << ": L1 difference " << l1 / sum << " after " << cpu.report.steps << " (CPU) and "
                    << gpu.report.steps << " (GL) steps");
    CHECK(l1 <= 1e-4 * sum);
}
