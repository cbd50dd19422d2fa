// The GL runtime: a compute shader built around the generated collide function
// runs on OSMesa and computes what the CPU computes.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/context.hpp>
#include <lbl/backend/gl/emit.hpp>
#include <lbl/backend/gl/glslang_check.hpp>
#include <lbl/backend/gl/scene_backend.hpp>
#include <lbl/backend/gl/seed_texture.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#include <lbl/codegen/expression.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/lighting.hpp>

#include <optional>
#include <sstream>

#include "gl_helpers.hpp"
#include "helpers.hpp"

using lbl::test::osmesa_or_skip;

using namespace lbl;

namespace {

template <class C>
void check_site_update_on_gl(const gl::Context& context, const C& collision) {
    constexpr int q = C::descriptor::q;
    const int sites = 1000;  // not a multiple of the work-group size
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> populations(static_cast<std::size_t>(sites) * q), density(sites);
    for (auto& v : populations) v = u(rng);
    for (auto& v : density) v = u(rng);

    std::ostringstream source;
    source << "#version 430\nlayout(local_size_x = 64) in;\n"
           << "layout(std430, binding = 0) buffer Populations { float populations[]; };\n"
           << "layout(std430, binding = 1) readonly buffer Density { float density_field[]; };\n"
           << glsl::glsl_function(codegen::record(collision)) << "void main() {\n"
           << "    uint site = gl_GlobalInvocationID.x;\n"
           << "    if (site >= " << sites << "u) return;\n"
           << "    float f[" << q << "];\n"
           << "    for (int i = 0; i < " << q << "; ++i) f[i] = populations[site * " << q << "u + uint(i)];\n"
           << "    collide(f, density_field[site]);\n"
           << "    for (int i = 0; i < " << q << "; ++i) populations[site * " << q << "u + uint(i)] = f[i];\n"
           << "}\n";
    const gl::ComputeProgram program(context, source.str());
    const gl::StorageBuffer f_buffer(context, populations), d_buffer(context, density);
    f_buffer.bind(0);
    d_buffer.bind(1);
    program.dispatch((sites + 63) / 64);
    const std::vector<float> result = f_buffer.read();

    double worst = 0.0;
    for (int s = 0; s < sites; ++s) {
        std::array<float, q> f;
        for (int i = 0; i < q; ++i) f[i] = populations[static_cast<std::size_t>(s) * q + i];
        collision.collide(f, density[s]);
        double scale = 0.0;
        for (float v : f) scale += v;
        for (int i = 0; i < q; ++i)
            worst = lbl::test::worst_of(worst, std::abs(double(result[static_cast<std::size_t>(s) * q + i]) - f[i]) / scale);
    }
    INFO("largest difference relative to the site density: " << worst);
    CHECK(worst < 1e-6);
}

// A collision that exists only in this file: moving directions relax towards their mean,
// the rest direction is untouched. Its shader comes from the same generator, no GL code added.
template <Descriptor D>
struct RelaxToMean {
    using descriptor = D;
    static constexpr int q = D::q;
    double rate = 0.4;
    [[nodiscard]] Matrix<D> lambda() const {
        Matrix<D> m = Matrix<D>::Identity();
        for (int i = 1; i < q; ++i)
            for (int j = 1; j < q; ++j) m(i, j) = (i == j ? 1.0 - rate : 0.0) + rate / (q - 1);
        return m;
    }
    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        V mean = f[1];
        for (int j = 2; j < q; ++j) mean = mean + f[j];
        mean = mean * constant<V>(1.0 / (q - 1));
        for (int i = 1; i < q; ++i) f[i] = f[i] + density * constant<V>(rate) * (mean - f[i]);
    }
};

}  // namespace

TEST_CASE("generated collide functions run on OSMesa and match the CPU", "[gl]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    INFO(context->version() << " on " << context->renderer());
    check_site_update_on_gl(*context, collision::TwoStream<D1Q2>(0.7));
    check_site_update_on_gl(*context, collision::SeedIsotropic<D3Q19>({0.9, 0.1}));
    check_site_update_on_gl(*context, collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(0.8)));
}

TEST_CASE("a shader the driver rejects is reported with its numbered source", "[gl]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    try {
        gl::ComputeProgram program(*context, "#version 430\nlayout(local_size_x = 1) in;\nvoid main() { y = 1.0; }\n");
        FAIL("expected a ShaderError");
    } catch (const glsl::ShaderError& e) {
        CHECK(std::string(e.what()).find("   3  void main() { y = 1.0; }") != std::string::npos);
    }
    // A buffer past the implementation's limit is refused before anything is allocated.
    const std::size_t too_many = static_cast<std::size_t>(context->max_storage_block() / 4 + 1);
    const std::vector<float> big(too_many);
    CHECK_THROWS_WITH(gl::StorageBuffer(*context, big), Catch::Matchers::Contains("exceeds the GL limit"));
}

namespace {

template <class L, class C>
void check_steps_match_cpu(const gl::Context& context, const C& collision, Extents e, Boundaries b) {
    using D = typename C::descriptor;
    Lattice<D, layout::SoA, float> cpu(e, b);
    test::fill_random(cpu, 21);
    for (int i = 0; i < D::q; ++i) cpu.set_inflow(i, 0.02 * (i + 1));
    const auto density = test::random_density<float>(e, 22);
    glsl::check_with_glslang(glsl::stream_collide_shader<L>(collision, e, b, true), glsl::Stage::compute);
    gl::Solver<L, C> gpu(context, collision, cpu, &density);
    for (int t = 0; t < 100; ++t) cpu::stream_collide(cpu, collision, density);
    gpu.step(100);
    Lattice<D, layout::SoA, float> back(e, b);
    gpu.download(back);
    const double worst = test::largest_population_difference(cpu, back);
    INFO(L::name << " " << e.nx << " x " << e.ny << " x " << e.nz << ": largest difference " << worst);
    CHECK(worst < 1e-5);
}

}  // namespace

TEST_CASE("100 GL compute steps match the CPU backend", "[gl]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    Boundaries mixed = Boundaries::open();
    mixed.axis[1] = BoundaryKind::periodic;
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.7));
    for (const Boundaries& b : {Boundaries::periodic(), Boundaries::open(), mixed}) {
        check_steps_match_cpu<layout::SoA>(*context, iso, Extents{12, 10, 9}, b);
        check_steps_match_cpu<layout::AoS>(*context, hg, Extents{12, 10, 9}, b);
        // AoSoA's GPU buffer: blocks over the site numbers (the last one partial on 5 x 3 x 7 and 301 x 1 x 1).
        check_steps_match_cpu<layout::AoSoA<8>>(*context, iso, Extents{12, 10, 9}, b);
        check_steps_match_cpu<layout::AoSoA<4>>(*context, hg, Extents{5, 3, 7}, b);
    }
    const collision::TwoStream<D1Q2> ts(0.7);
    Boundaries open_x;
    open_x.axis[0] = BoundaryKind::open;
    for (const Boundaries& b : {Boundaries::periodic(), open_x}) {
        check_steps_match_cpu<layout::SoA>(*context, ts, Extents{301, 1, 1}, b);
        check_steps_match_cpu<layout::AoS>(*context, ts, Extents{301, 1, 1}, b);
        check_steps_match_cpu<layout::AoSoA<8>>(*context, ts, Extents{301, 1, 1}, b);
    }
}

TEST_CASE("the D measured on the GL path agrees with formulas (5) and (8)", "[gl][diffusion]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    auto on_gl = [&](const auto& collision) {
        return [&](auto& lattice, long long steps) {
            gl::Solver<layout::SoA, std::decay_t<decltype(collision)>> gpu(*context, collision, lattice);
            gpu.step(static_cast<int>(steps));
            gpu.download(lattice);
        };
    };
    for (double rho : {0.2, 0.8}) {
        const collision::TwoStream<D1Q2> c(rho);
        const auto m = analysis::measure_diffusion<layout::SoA, float>(c, Extents{2048}, 300, 900, on_gl(c));
        CHECK(std::abs(m.mean_diffusion - analysis::diffusion_formula(c)) / analysis::diffusion_formula(c) < 0.005);
    }
    for (const ScatteringCoefficients s : {ScatteringCoefficients{0.9, 0.1}, ScatteringCoefficients{1.5, 0.1}}) {
        const collision::SeedIsotropic<D3Q19> c(s);
        const auto m = analysis::measure_diffusion<layout::SoA, float>(c, Extents{1024, 1, 1}, 100, 400, on_gl(c));
        CHECK(std::abs(m.mean_diffusion - analysis::diffusion_formula(c)) / analysis::diffusion_formula(c) < 0.005);
    }
}

TEST_CASE("the EGL device platform runs the same step", "[gl][egl]") {
    std::optional<gl::Context> context;
    try {
        context.emplace(gl::Context::egl());
        test::keep_loaded_libraries_for_leak_reports();
    } catch (const gl::Unavailable& e) {
        WARN("EGL test skipped: " << e.what());
        return;
    }
    INFO(context->version() << " on " << context->renderer());
    check_steps_match_cpu<layout::SoA>(*context,
                                       collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(0.7)),
                                       Extents{12, 10, 9}, Boundaries::open());
    CHECK_THROWS_WITH(gl::Context::create("wayland"), Catch::Matchers::Contains("not one of osmesa, egl"));
}

TEST_CASE("a collision defined in a test file runs as a generated shader", "[gl]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    check_site_update_on_gl(*context, RelaxToMean<D3Q19>{});
    Boundaries mixed = Boundaries::periodic();
    mixed.axis[2] = BoundaryKind::open;
    check_steps_match_cpu<layout::SoA>(*context, RelaxToMean<D3Q19>{}, Extents{9, 8, 7}, mixed);
}

TEST_CASE("the seed's fragment-shader texture path matches the CPU", "[gl][texture]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.7));
    auto check = [&](const auto& collision, Boundaries b) {
        const Extents e{8, 8, 8};
        Lattice<D3Q19, layout::SoA, float> cpu(e, b);
        test::fill_random(cpu, 31);
        for (int i = 0; i < 19; ++i) cpu.set_inflow(i, 0.02 * (i + 1));
        const auto density = test::random_density<float>(e, 32);
        const std::string source = glsl::seed_texture_shader(collision, 8, b, true);
        glsl::check_with_glslang(source, glsl::Stage::fragment);
        glsl::check_with_glslang(std::string(glsl::templates::fullscreen), glsl::Stage::vertex);
        gl::SeedTextureSolver<std::decay_t<decltype(collision)>> gpu(*context, collision, cpu, density);
        gpu.step(100);
        for (int t = 0; t < 100; ++t) cpu::stream_collide(cpu, collision, density);
        cpu::stream_collide(cpu, collision::Vacuum<D3Q19>{});  // the seed stores the streamed state
        Lattice<D3Q19, layout::SoA, float> back(e, b);
        gpu.download(back);
        double worst = 0.0;
        for (std::size_t s = 0; s < e.sites(); ++s)
            for (int i = 0; i < 19; ++i)
                worst = lbl::test::worst_of(worst, std::abs(double(back(s, i)) - cpu(s, i)) / std::max(cpu.site_density(s), 1e-3));
        INFO("largest difference " << worst);
        CHECK(worst < 1e-5);
    };
    check(iso, Boundaries::periodic());
    check(hg, Boundaries::open());
    Lattice<D3Q19, layout::SoA, float> odd(Extents{6, 6, 6});
    CHECK_THROWS_WITH(gl::SeedTextureSolver<collision::SeedIsotropic<D3Q19>>(
                          *context, iso, odd, test::random_density<float>(Extents{6, 6, 6}, 1)),
                      Catch::Matchers::Contains("N divisible by 4"));
}

TEST_CASE("CPU and GL light a scene to the same steady state", "[gl][scene]") {
    auto context = osmesa_or_skip();
    if (!context) return;
    const Extents e{16, 14, 18};
    std::vector<float> v(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const double r2 = (x - 7.5) * (x - 7.5) + (y - 6.5) * (y - 6.5) + (z - 9) * (z - 9);
                v[e.site(x, y, z)] = r2 < 36 ? float(1 - r2 / 36) : 0.0f;
            }
    scene::Scene sc;
    sc.extents = e;
    sc.density = DensityField<float>(e, v);
    sc.sun = scene::Sun{{0.4, 0.3, -1}, 1};
    sc.sky = 0.05;
    scene::LightingSettings ls;
    // The same number of steps on both, far past convergence: what differs is rounding, not stopping time.
    ls.steady.tolerance = 1e-12;
    ls.steady.max_steps = 1500;
    ls.steady.progress = 0;
    for (const auto& [g, model] : {std::pair{0.0, scene::Model::seed}, std::pair{0.6, scene::Model::seed},
                                   std::pair{0.0, scene::Model::physical}, std::pair{0.6, scene::Model::physical}}) {
        sc.medium.g = g;
        sc.medium.model = model;
        const auto cpu = scene::light_scene(sc, ls, kernels::lbl_kernels());
        const auto gpu = scene::light_scene(sc, ls, kernels::lbl_kernels(), scene::Device::gl(*context));
        REQUIRE(cpu.report.residual < 1e-6);
        REQUIRE(gpu.report.residual < 1e-6);
        double peak = 0, worst = 0, worst_uncollided = 0;
        for (std::size_t s = 0; s < e.sites(); ++s) {
            peak = std::max(peak, double(cpu.total[s]));
            worst = lbl::test::worst_of(worst, std::abs(double(cpu.total[s]) - gpu.total[s]));
            worst_uncollided = lbl::test::worst_of(worst_uncollided, std::abs(double(cpu.uncollided[s]) - gpu.uncollided[s]));
        }
        double l1 = 0, sum = 0;
        for (std::size_t s = 0; s < e.sites(); ++s) {
            l1 += std::abs(double(cpu.total[s]) - gpu.total[s]);
            sum += cpu.total[s];
        }
        // Compensated rest balance and precise GLSL temporaries: both round alike, to a few ulp
        // (measured 4.8e-7 = 1.7e-7 of the peak; with plain sums and contracting drivers 9.4e-5);
        // the physical model's exp differs by an ulp or two between xsimd and the driver.
        CHECK(l1 <= 1e-6 * sum);
        INFO(scene::to_string(model) << ", g = " << g << ": largest difference " << worst << " of a peak " << peak
                                     << " after " << cpu.report.steps << " (CPU) and " << gpu.report.steps
                                     << " (GL) steps");
        CHECK(worst <= 1e-6 * peak);
        CHECK(worst_uncollided <= 1e-5 * peak);
        // The light by direction, kept for an anisotropic lattice phase, reads back alike from both.
        REQUIRE(cpu.directional.size() == gpu.directional.size());
        CHECK(cpu.directional.empty() == (g == 0.0));
        CHECK(cpu.uncollided_directions == gpu.uncollided_directions);
        double worst_direction = 0;
        for (std::size_t k = 0; k < cpu.directional.size(); ++k)
            worst_direction = lbl::test::worst_of(worst_direction, std::abs(double(cpu.directional[k]) - gpu.directional[k]));
        CHECK(worst_direction <= 1e-6 * peak);
    }
}
