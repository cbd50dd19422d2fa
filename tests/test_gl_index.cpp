// The generated index functions run on OSMesa and compute, for every site and
// direction, what the C++ side computes: each layout's population index (AoS,
// SoA, AoSoA), the site numbering and the pull (the source site, wrapped, and
// whether it lies beyond an open face), on odd shapes and boundary mixes.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/context.hpp>
#include <lbl/backend/gl/index_functions.hpp>
#include <lbl/backend/gl/stream_collide_shader.hpp>
#include <lbl/layout/pull.hpp>

#include <bit>
#include <cstdint>
#include <optional>
#include <set>
#include <sstream>

#include "gl_helpers.hpp"
#include "helpers.hpp"

using lbl::test::osmesa_or_skip;

using namespace lbl;

namespace {

const std::vector<Extents> odd_shapes = {Extents{5, 3, 7}, Extents{1, 1, 9}, Extents{13, 2, 1}};

std::vector<Boundaries> boundary_mixes() {
    Boundaries open_y = Boundaries::periodic();
    open_y.axis[1] = BoundaryKind::open;
    Boundaries periodic_y = Boundaries::open();
    periodic_y.axis[1] = BoundaryKind::periodic;
    return {Boundaries::periodic(), Boundaries::open(), open_y, periodic_y};
}

// Runs `body` (GLSL statements of `uint k` that write `per_item` values of result[]) for every
// k < items, after `declarations`; returns result[].
std::vector<std::uint32_t> run_per_item(const gl::Context& context, const std::string& declarations,
                                        const std::string& body, std::size_t items, std::size_t per_item) {
    std::ostringstream source;
    source << "#version 430\nlayout(local_size_x = 64) in;\n"
           << "layout(std430, binding = 0) writeonly buffer Result { uint result[]; };\n"
           << declarations << "void main() {\n"
           << "    uint k = gl_GlobalInvocationID.x;\n"
           << "    if (k >= " << items << "u) return;\n"
           << body << "}\n";
    const gl::ComputeProgram program(context, source.str());
    const gl::StorageBuffer result(context, std::vector<float>(items * per_item));
    result.bind(0);
    program.dispatch(static_cast<unsigned>((items + 63) / 64));
    std::vector<std::uint32_t> out;
    for (float v : result.read()) out.push_back(std::bit_cast<std::uint32_t>(v));
    return out;
}

template <Layout L, int Q>
void check_population_index(const gl::Context& context, Extents e) {
    const std::size_t sites = e.sites(), size = L::template flat_size<Q>(sites);
    const auto gpu = run_per_item(
        context, glsl::population_function<L, Q>(sites),
        "    result[k] = population(k / " + std::to_string(Q) + "u, int(k % " + std::to_string(Q) + "u));\n", sites * Q,
        1);
    std::size_t mismatches = 0, out_of_range = 0;
    std::set<std::size_t> used;
    for (std::size_t s = 0; s < sites; ++s)
        for (int i = 0; i < Q; ++i) {
            const std::size_t cpu = L::template population<Q>(s, static_cast<std::size_t>(i), sites);
            mismatches += gpu[s * Q + i] != cpu;
            out_of_range += cpu >= size;
            used.insert(cpu);
        }
    INFO(L::name << " q = " << Q << ", " << e.nx << " x " << e.ny << " x " << e.nz);
    CHECK(mismatches == 0);
    CHECK(out_of_range == 0);         // inside the buffer the solver allocates
    CHECK(used.size() == sites * Q);  // and every population in its own slot
}

}  // namespace

TEST_CASE("each layout's generated GLSL index is its C++ index, for every site and direction", "[gl][index]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    for (const Extents& e : odd_shapes) {
        check_population_index<layout::AoS, 19>(*context, e);
        check_population_index<layout::SoA, 19>(*context, e);
        check_population_index<layout::AoSoA<8>, 19>(*context, e);
        check_population_index<layout::AoSoA<4>, 27>(*context, e);
        check_population_index<layout::AoSoA<16>, 2>(*context, e);
    }
}

TEST_CASE("the generated site numbering and pull are the C++ ones, for every site and velocity", "[gl][index]") {
    const auto context = osmesa_or_skip();
    if (!context) return;
    using D = D3Q27;  // every velocity of the unit cube
    constexpr int q = D::q;
    for (const Extents& e : odd_shapes)
        for (const Boundaries& b : boundary_mixes()) {
            const std::string declarations = "const ivec3 C[" + std::to_string(q) + "] = ivec3[" + std::to_string(q) +
                                             "](" + glsl::velocities_literal<D>() + ");\n" +
                                             glsl::site_coordinates_function(e) + glsl::site_number_function(e) +
                                             glsl::pull_function(e, b);
            const std::string body = "    uint site = k / " + std::to_string(q) +
                                     "u;\n"
                                     "    ivec3 r;\n"
                                     "    site_coordinates(site, r);\n"
                                     "    ivec3 s;\n"
                                     "    bool outside = pull_source(r, C[k % " +
                                     std::to_string(q) +
                                     "u], s);\n"
                                     "    uint base = 6u * k;\n"
                                     "    result[base] = site_number(r);\n"
                                     "    result[base + 1u] = uint(s.x);\n"
                                     "    result[base + 2u] = uint(s.y);\n"
                                     "    result[base + 3u] = uint(s.z);\n"
                                     "    result[base + 4u] = site_number(s);\n"
                                     "    result[base + 5u] = outside ? 1u : 0u;\n";
            const auto gpu = run_per_item(*context, declarations, body, e.sites() * q, 6);
            std::size_t mismatches = 0, rule_mismatches = 0, outside_count = 0;
            for (std::size_t site = 0; site < e.sites(); ++site) {
                const auto r = site_coordinates(static_cast<long long>(site), e);
                if (e.site(r[0], r[1], r[2]) != site) ++mismatches;  // the CPU's numbering
                for (int i = 0; i < q; ++i) {
                    const std::array<long long, 3> c{D::c[i][0], D::c[i][1], D::c[i][2]};
                    const Pull<long long> pull = pull_source(r, c, e, b);
                    const std::uint32_t* g = &gpu[6 * (site * q + static_cast<std::size_t>(i))];
                    const auto& s = pull.source;
                    const bool same = g[0] == site && g[1] == s[0] && g[2] == s[1] && g[3] == s[2] &&
                                      g[4] == e.site(s[0], s[1], s[2]) && (g[5] == 1) == pull.outside;
                    mismatches += !same;
                    outside_count += pull.outside;
                    // The rule as the streaming step states it: r - c, wrapped; beyond an open face, the inflow.
                    bool beyond_open_face = false;
                    for (int a = 0; a < 3; ++a) {
                        const long long s = r[a] - c[a];
                        const bool beyond = s < 0 || s >= e[a];
                        beyond_open_face = beyond_open_face || (beyond && !b.is_periodic(a));
                        rule_mismatches += pull.source[a] != ((s % e[a]) + e[a]) % e[a];
                    }
                    rule_mismatches += beyond_open_face != pull.outside;
                }
            }
            INFO(e.nx << " x " << e.ny << " x " << e.nz << ", periodic axes " << b.is_periodic(0) << b.is_periodic(1)
                      << b.is_periodic(2) << ": " << outside_count << " pulls from outside");
            CHECK(mismatches == 0);
            CHECK(rule_mismatches == 0);
            CHECK((outside_count > 0) == glsl::has_open_face(b));
        }
}
