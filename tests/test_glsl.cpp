// The GLSL of a collision comes from the same collide<V> the CPU runs: recorded
// with the symbolic type, the graph computes exactly what collide<double> does,
// and the printed function compiles with glslang. A collision defined here, in
// a test file, gets its shader the same way, with no GL code touched. The index
// arithmetic (each layout's index, the site numbering, the pull) is recorded
// with the symbolic integer type from the templates the C++ side runs, and
// computes what they compute.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/emit.hpp>
#include <lbl/backend/gl/glslang_check.hpp>
#include <lbl/backend/gl/index_functions.hpp>
#include <lbl/codegen/expression.hpp>
#include <lbl/codegen/integer.hpp>
#include <lbl/collision/uncollided.hpp>
#include <lbl/layout/pull.hpp>

#include <sstream>

#include "helpers.hpp"

using namespace lbl;

namespace {

// A policy the library does not have: each moving direction keeps a fraction `keep`, and the
// rest is shared equally by its two neighbours in the order of the descriptor.
template <Descriptor D>
struct RingMixing {
    using descriptor = D;
    static constexpr int q = D::q;
    double keep = 0.6;

    [[nodiscard]] Matrix<D> lambda() const {
        Matrix<D> m = Matrix<D>::Zero();
        m(0, 0) = 1.0;
        for (int j = 1; j < q; ++j) {
            m(j, j) = keep;
            m(1 + (j % (q - 1)), j) += (1 - keep) / 2;
            m(1 + ((j + q - 3) % (q - 1)), j) += (1 - keep) / 2;
        }
        return m;
    }
    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        std::array<V, q> out = f;
        for (int i = 1; i < q; ++i) {
            const V from_neighbours = constant<V>((1 - keep) / 2) *
                                      (f[1 + (i % (q - 1))] + f[1 + ((i + q - 3) % (q - 1))]);
            out[i] = f[i] + density * (from_neighbours - constant<V>(1 - keep) * f[i]);
        }
        f = out;
    }
};
static_assert(Collision<RingMixing<D3Q19>>);

template <class C>
void check_same_arithmetic(const C& collision) {
    constexpr int q = C::descriptor::q;
    const auto update = codegen::record(collision);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 20; ++trial) {
        std::array<double, q> f;
        for (auto& v : f) v = u(rng);
        if constexpr (leaves_rest_out<C>) f[0] = 0.0;  // its rest population is 0 throughout
        const double density = u(rng);
        const auto symbolic = codegen::evaluate(update, f, density);
        collision.collide(f, density);
        for (int i = 0; i < q; ++i) CHECK(symbolic[i] == f[i]);  // bit for bit
    }
}

template <int Q>
std::string compute_shader(const codegen::SiteUpdate<Q>& update) {
    std::ostringstream s;
    s << "#version 430\nlayout(local_size_x = 64) in;\n"
      << "layout(std430, binding = 0) buffer Populations { float populations[]; };\n"
      << "layout(std430, binding = 1) readonly buffer Density { float density_field[]; };\n"
      << glsl::glsl_function(update) << "void main() {\n"
      << "    uint site = gl_GlobalInvocationID.x;\n"
      << "    float f[" << Q << "];\n"
      << "    for (int i = 0; i < " << Q << "; ++i) f[i] = populations[site * " << Q << "u + uint(i)];\n"
      << "    collide(f, density_field[site]);\n"
      << "    for (int i = 0; i < " << Q << "; ++i) populations[site * " << Q << "u + uint(i)] = f[i];\n"
      << "}\n";
    return s.str();
}

}  // namespace

TEST_CASE("the recorded site update is the CPU's arithmetic, bit for bit", "[glsl]") {
    check_same_arithmetic(collision::TwoStream<D1Q2>(0.7));
    check_same_arithmetic(collision::SeedIsotropic<D3Q19>({0.9, 0.1}));
    check_same_arithmetic(collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(0.8)));
    check_same_arithmetic(RingMixing<D3Q19>{});
    check_same_arithmetic(collision::SeedIsotropic<D3Q19, collision::non_absorbing>({0.9, 0.0}));
    check_same_arithmetic(collision::SeedAnisotropic<D3Q19, phase::HenyeyGreenstein, collision::non_absorbing>(
        {0.9, 0.0}, phase::HenyeyGreenstein(0.8)));
}

TEST_CASE("every generated collide function compiles with glslang", "[glsl]") {
    CHECK_NOTHROW(glsl::check_with_glslang(compute_shader(codegen::record(collision::TwoStream<D1Q2>(0.7))),
                                           glsl::Stage::compute));
    CHECK_NOTHROW(glsl::check_with_glslang(compute_shader(codegen::record(collision::SeedIsotropic<D3Q19>({0.9, 0.1}))),
                                           glsl::Stage::compute));
    const auto hg = codegen::record(collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(0.8)));
    CHECK_NOTHROW(glsl::check_with_glslang(compute_shader(hg), glsl::Stage::compute));
    CHECK_NOTHROW(glsl::check_with_glslang(compute_shader(codegen::record(RingMixing<D3Q19>{})), glsl::Stage::compute));
    CHECK_NOTHROW(glsl::check_with_glslang(
        compute_shader(codegen::record(collision::SeedIsotropic<D3Q19, collision::non_absorbing>({0.9, 0.0}))),
        glsl::Stage::compute));
    CHECK_NOTHROW(glsl::check_with_glslang(
        compute_shader(
            codegen::record(collision::SeedAnisotropic<D3Q19, phase::HenyeyGreenstein, collision::non_absorbing>(
                {0.9, 0.0}, phase::HenyeyGreenstein(0.8)))),
        glsl::Stage::compute));
}

TEST_CASE("a generated collide reads only the populations it uses and writes only those it changes", "[glsl]") {
    // Without absorption the rest population is neither read nor computed.
    for (const std::string& source :
         {glsl::glsl_function(codegen::record(collision::SeedIsotropic<D3Q19, collision::non_absorbing>({0.9, 0.0}))),
          glsl::glsl_function(
              codegen::record(collision::SeedAnisotropic<D3Q19, phase::HenyeyGreenstein, collision::non_absorbing>(
                  {0.9, 0.0}, phase::HenyeyGreenstein(0.8))))}) {
        CHECK(source.find("f0") == std::string::npos);
        CHECK(source.find("float f1 = f[1];") != std::string::npos);
    }
    const std::string full = glsl::glsl_function(codegen::record(collision::SeedIsotropic<D3Q19>({0.9, 0.1})));
    CHECK(full.find("float f0 = f[0];") != std::string::npos);
    // The uncollided light leaves the rest direction out too (leaves_rest_out): f_0 is never read,
    // and the step neither loads nor stores its slot.
    const std::string uncollided = glsl::glsl_function(codegen::record(collision::Uncollided<D3Q19>({0.9, 0.1})));
    CHECK(uncollided.find("f0") == std::string::npos);
}

TEST_CASE("generated GLSL is compact: shared terms once, constants as literals", "[glsl]") {
    const auto iso = codegen::record(collision::SeedIsotropic<D3Q19>({0.9, 0.1}));
    const std::string source = glsl::glsl_function(iso);
    CHECK(source.find("0.0833333358") != std::string::npos);  // fl(1/12), the axial weight
    CHECK(source.find("0.0416666679") != std::string::npos);  // fl(1/24), the diagonal weight
    // O(q) isotropic update: a few statements per direction, not q per direction (most of them the
    // two compensated sums of the rest balance, four operations per direction each).
    CHECK(std::count(source.begin(), source.end(), '\n') < 20 * 19);
    // Without absorption there is no rest balance, and no compensated sum.
    const std::string pruned = glsl::glsl_function(
        codegen::record(collision::SeedIsotropic<D3Q19, collision::non_absorbing>({0.9, 0.0})));
    CHECK(std::count(pruned.begin(), pruned.end(), '\n') < 8 * 19);
}

TEST_CASE("a shader that does not compile is reported with its numbered source", "[glsl]") {
    try {
        glsl::check_with_glslang("#version 430\nlayout(local_size_x = 1) in;\nvoid main() { float x = y; }\n",
                                 glsl::Stage::compute);
        FAIL("expected a ShaderError");
    } catch (const glsl::ShaderError& e) {
        const std::string what = e.what();
        CHECK(what.find("'y' : undeclared identifier") != std::string::npos);
        CHECK(what.find("   3  void main() { float x = y; }") != std::string::npos);
    }
}

TEST_CASE("symbolic integers fold, convert and parenthesise as GLSL needs", "[glsl][index]") {
    using codegen::Bool, codegen::Int, codegen::Type;
    const Int x = Int::variable("x", Type::int32), y = Int::variable("y", Type::int32);
    const Int z = Int::variable("z", Type::int32);
    const Int site = Int::variable("site", Type::uint32);
    // A size-1 axis or a literal operand leaves no code.
    CHECK(glsl::expression(x % 1) == "0");
    CHECK(glsl::expression((x + 0) * 1 - 0) == "x");
    CHECK(glsl::expression(x * 0 + site) == "site");
    CHECK(glsl::expression(Int(3) * 4 + x) == "12 + x");
    // Signed meets unsigned: converted, as C++ converts it; literals take the type they meet.
    CHECK(glsl::expression(x + site) == "uint(x) + site");
    CHECK(glsl::expression(site * 19 + x) == "site * 19u + uint(x)");
    // Integer operators group from the left.
    CHECK(glsl::expression(x - (y + z)) == "x - (y + z)");
    CHECK(glsl::expression(x - y + z) == "x - y + z");
    CHECK(glsl::expression(x * (y / z)) == "x * (y / z)");
    CHECK(glsl::expression((x + y) % z) == "(x + y) % z");
    CHECK(glsl::expression(Bool(false) || x < 3) == "x < 3");
    CHECK(glsl::expression(Bool(true) && !(x >= 3)) == "!(x >= 3)");
    CHECK(glsl::expression(x < 0 || x >= 5 || y < 0) == "x < 0 || x >= 5 || y < 0");
    const Int wrapped = codegen::select(x < 0, x + 5, codegen::select(x >= 5, x - 5, x));
    CHECK(glsl::expression(wrapped) == "x < 0 ? x + 5 : (x >= 5 ? x - 5 : x)");
    CHECK(glsl::expression(codegen::select(Bool(true), x, y)) == "x");
    CHECK(codegen::evaluate(wrapped, {{"x", -1}}) == 4);
    CHECK(codegen::evaluate(wrapped, {{"x", 5}}) == 0);
    // 32-bit arithmetic, and refusals where GLSL leaves the result undefined.
    CHECK(codegen::evaluate(site - 1, {{"site", 0}}) == 4294967295LL);
    CHECK_THROWS_AS(codegen::evaluate(x % 3, {{"x", -1}}), std::domain_error);
    CHECK_THROWS_AS(codegen::evaluate(x * 65536 * 65536, {{"x", 1}}), std::overflow_error);
    CHECK_THROWS_AS(codegen::evaluate(x + 1, {}), std::invalid_argument);
}

namespace {

template <Layout L, int Q>
void check_recorded_population(Extents e) {
    using codegen::Int, codegen::Type;
    const std::size_t sites = e.sites();
    const Int index = L::template population<Q>(Int::variable("site", Type::uint32),
                                                codegen::as_unsigned(Int::variable("i", Type::int32)),
                                                Int(static_cast<long long>(sites)));
    std::size_t mismatches = 0;
    for (std::size_t s = 0; s < sites; ++s)
        for (int i = 0; i < Q; ++i)
            mismatches += codegen::evaluate(index, {{"site", static_cast<long long>(s)}, {"i", i}}) !=
                          static_cast<long long>(L::template population<Q>(s, static_cast<std::size_t>(i), sites));
    INFO(L::name << " q = " << Q << ", " << e.nx << " x " << e.ny << " x " << e.nz);
    CHECK(mismatches == 0);
}

std::array<codegen::Int, 3> ivec3_variable(const std::string& name) {
    using codegen::Int, codegen::Type;
    return {Int::variable(name + ".x", Type::int32), Int::variable(name + ".y", Type::int32),
            Int::variable(name + ".z", Type::int32)};
}

}  // namespace

TEST_CASE("the recorded index arithmetic computes what the C++ templates compute", "[glsl][index]") {
    Boundaries mixed = Boundaries::open();
    mixed.axis[1] = BoundaryKind::periodic;
    for (const Extents& e : {Extents{5, 3, 7}, Extents{1, 1, 9}, Extents{13, 2, 1}}) {
        check_recorded_population<layout::AoS, 19>(e);
        check_recorded_population<layout::SoA, 19>(e);
        check_recorded_population<layout::AoSoA<8>, 19>(e);
        check_recorded_population<layout::AoSoA<4>, 27>(e);

        const codegen::Int site_variable = codegen::Int::variable("site", codegen::Type::uint32);
        const auto coordinates = site_coordinates(codegen::as_signed(site_variable), e);
        const auto number = site_number(ivec3_variable("r"), e);
        for (const Boundaries& b : {Boundaries::periodic(), Boundaries::open(), mixed}) {
            const auto pull = pull_source(ivec3_variable("r"), ivec3_variable("c"), e, b);
            std::size_t mismatches = 0;
            for (std::size_t site = 0; site < e.sites(); ++site) {
                const auto r = site_coordinates(static_cast<long long>(site), e);
                const codegen::Bindings at_site{
                    {"site", static_cast<long long>(site)}, {"r.x", r[0]}, {"r.y", r[1]}, {"r.z", r[2]}};
                for (int a = 0; a < 3; ++a) mismatches += codegen::evaluate(coordinates[a], at_site) != r[a];
                mismatches += codegen::evaluate(number, at_site) != static_cast<long long>(site);
                for (int i = 0; i < D3Q27::q; ++i) {
                    const std::array<long long, 3> c{D3Q27::c[i][0], D3Q27::c[i][1], D3Q27::c[i][2]};
                    codegen::Bindings at = at_site;
                    at.insert({{"c.x", c[0]}, {"c.y", c[1]}, {"c.z", c[2]}});
                    const Pull<long long> expected = pull_source(r, c, e, b);
                    for (int a = 0; a < 3; ++a)
                        mismatches += codegen::evaluate(pull.source[a], at) != expected.source[a];
                    mismatches += codegen::evaluate(pull.outside, at) != expected.outside;
                }
            }
            INFO(e.nx << " x " << e.ny << " x " << e.nz);
            CHECK(mismatches == 0);
        }
    }
}

TEST_CASE("the generated index functions compile with glslang and keep the index of the GL buffers", "[glsl][index]") {
    // The GPU buffers' index as the hand-written GLSL had it.
    CHECK(glsl::population_function<layout::AoS, 19>(1080) ==
          "uint population(uint site, int i) {\n    return site * 19u + uint(i);\n}\n");
    CHECK(glsl::population_function<layout::SoA, 19>(1080) ==
          "uint population(uint site, int i) {\n    return uint(i) * 1080u + site;\n}\n");
    // A periodic axis, or one of a single site, leaves no code in the pull.
    const std::string periodic_line = glsl::pull_function(Extents{1, 1, 9}, Boundaries::periodic());
    CHECK(periodic_line.find("s.x = 0;") != std::string::npos);
    CHECK(periodic_line.find("return false;") != std::string::npos);
    const std::string open_line = glsl::pull_function(Extents{1, 1, 9}, Boundaries::open());
    CHECK(open_line.find("return false;") == std::string::npos);

    Boundaries mixed = Boundaries::open();
    mixed.axis[1] = BoundaryKind::periodic;
    auto shader = [](const std::string& population, Extents e, const Boundaries& b) {
        return "#version 430\nlayout(local_size_x = 64) in;\n"
               "layout(std430, binding = 0) writeonly buffer Result { uint result[]; };\n" +
               population + glsl::site_coordinates_function(e) + glsl::site_number_function(e) +
               glsl::pull_function(e, b) +
               "void main() {\n"
               "    uint site = gl_GlobalInvocationID.x;\n"
               "    ivec3 r;\n"
               "    site_coordinates(site, r);\n"
               "    ivec3 s;\n"
               "    bool outside = pull_source(r, ivec3(1, 0, -1), s);\n"
               "    result[site] = outside ? 0u : population(site_number(s), 1);\n"
               "}\n";
    };
    for (const Extents& e : {Extents{5, 3, 7}, Extents{1, 1, 9}, Extents{13, 2, 1}})
        for (const Boundaries& b : {Boundaries::periodic(), Boundaries::open(), mixed}) {
            CHECK_NOTHROW(glsl::check_with_glslang(shader(glsl::population_function<layout::AoS, 19>(e.sites()), e, b),
                                                   glsl::Stage::compute));
            CHECK_NOTHROW(glsl::check_with_glslang(shader(glsl::population_function<layout::SoA, 19>(e.sites()), e, b),
                                                   glsl::Stage::compute));
            CHECK_NOTHROW(glsl::check_with_glslang(
                shader(glsl::population_function<layout::AoSoA<8>, 19>(e.sites()), e, b), glsl::Stage::compute));
        }
}
