#pragma once
// The index arithmetic of the GL shaders as GLSL functions, generated from the
// C++ templates the CPU side runs (the layout's population index, the site
// numbering and the pull of layout/pull.hpp) by instantiating them with
// codegen::Int. Extents and boundary kinds become literals, so a periodic
// face or an axis of one site leaves no code.
#include <array>
#include <cstddef>
#include <string>

#include "lbl/backend/gl/emit.hpp"
#include "lbl/codegen/integer.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/layout/layout.hpp"
#include "lbl/layout/pull.hpp"

namespace lbl::glsl {

namespace detail {

inline std::array<codegen::Int, 3> ivec3_variable(const std::string& name) {
    using codegen::Int, codegen::Type;
    return {Int::variable(name + ".x", Type::int32), Int::variable(name + ".y", Type::int32),
            Int::variable(name + ".z", Type::int32)};
}

}  // namespace detail

/// `uint population(uint site, int i)`: where layout L keeps direction i of a site in a GPU buffer
/// of `sites` sites (L::flat_size<q>(sites) entries).
template <Layout L, int Q>
std::string population_function(std::size_t sites) {
    using codegen::Int, codegen::Type;
    const Int site = Int::variable("site", Type::uint32);
    const Int i = codegen::as_unsigned(Int::variable("i", Type::int32));
    const Int index = L::template population<Q>(site, i, Int(static_cast<long long>(sites)));
    return integer_function("uint population(uint site, int i)", {{"return", index, Type::uint32}});
}

/// `void site_coordinates(uint site, out ivec3 r)`: the coordinates of a site number.
inline std::string site_coordinates_function(const Extents& e) {
    using codegen::Int, codegen::Type;
    const auto r = site_coordinates(codegen::as_signed(Int::variable("site", Type::uint32)), e);
    return integer_function("void site_coordinates(uint site, out ivec3 r)",
                            {{"r.x", r[0], Type::int32}, {"r.y", r[1], Type::int32}, {"r.z", r[2], Type::int32}});
}

/// `uint site_number(ivec3 r)`: the number of the site at r.
inline std::string site_number_function(const Extents& e) {
    return integer_function("uint site_number(ivec3 r)",
                            {{"return", site_number(detail::ivec3_variable("r"), e), codegen::Type::uint32}});
}

/// `bool pull_source(ivec3 r, ivec3 c, out ivec3 s)`: the site s that the pull of velocity c at
/// site r reads, wrapped on every axis; true where r - c lies beyond an open face (the inflow).
inline std::string pull_function(const Extents& e, const Boundaries& b) {
    using codegen::Type;
    const auto pull = pull_source(detail::ivec3_variable("r"), detail::ivec3_variable("c"), e, b);
    return integer_function("bool pull_source(ivec3 r, ivec3 c, out ivec3 s)", {{"s.x", pull.source[0], Type::int32},
                                                                                {"s.y", pull.source[1], Type::int32},
                                                                                {"s.z", pull.source[2], Type::int32},
                                                                                {"return", pull.outside}});
}

}  // namespace lbl::glsl
