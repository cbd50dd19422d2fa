#pragma once
// The compute shader of one stream-collide step: the scaffolding in
// shaders/stream_collide.comp with the scene's constants (site count,
// velocities) as literals, the generated index functions (the layout's index,
// the site numbering and the pull, their extents and boundary kinds as
// literals) and the collision's generated site update. Density and inflow stay
// buffers, declared only where the scene has them: the inflow if a face is
// open, the density for a density field, a source's strength (its shares as
// literals) where the lighting adds one (core/source.hpp). A collision that leaves the rest
// direction out has its rest slot neither read nor written; a site of density 0
// is not collided (the identity).
#include <span>
#include <sstream>
#include <string>

#include "lbl/backend/gl/emit.hpp"
#include "lbl/backend/gl/index_functions.hpp"
#include "lbl/backend/gl/shader_templates.hpp"
#include "lbl/codegen/expression.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/layout/layout.hpp"

namespace lbl::glsl {

inline constexpr int group_size = 64;

/// Replaces every {{key}} of `text` by `value`.
inline void substitute(std::string& text, const std::string& key, const std::string& value) {
    const std::string mark = "{{" + key + "}}";
    for (std::size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at + value.size()))
        text.replace(at, mark.size(), value);
}

/// The descriptor's velocities as the elements of a GLSL ivec3 array.
template <Descriptor D>
std::string velocities_literal() {
    std::ostringstream velocities;
    for (int i = 0; i < D::q; ++i) {
        velocities << (i ? ", " : "") << "ivec3(";
        for (int a = 0; a < 3; ++a) velocities << (a ? ", " : "") << (a < D::d ? D::c[i][a] : 0);
        velocities << ")";
    }
    return velocities.str();
}

/// Whether light enters through some face: only then does a shader read an inflow.
inline bool has_open_face(const Boundaries& b) { return !b.is_periodic(0) || !b.is_periodic(1) || !b.is_periodic(2); }

/// The step's shader for a collision given by its generated site update `collide` (a GLSL
/// `void collide(inout float f[q], float density)`) and its first direction (1: the rest
/// direction is left out); `source_share`, if not empty, adds a source of those shares per direction.
template <Layout L, Descriptor D>
std::string stream_collide_shader(const std::string& collide, int first_direction, const Extents& e,
                                  const Boundaries& b, bool with_density,
                                  std::span<const double> source_share = {}) {
    std::string s(templates::stream_collide);
    substitute(s, "GROUP_SIZE", std::to_string(group_size));
    substitute(s, "Q", std::to_string(D::q));
    substitute(s, "SITES", std::to_string(e.sites()));
    substitute(s, "VELOCITIES", velocities_literal<D>());
    substitute(s, "INDEX_FUNCTIONS",
               population_function<L, D::q>(e.sites()) + site_coordinates_function(e) + site_number_function(e) +
                   pull_function(e, b));
    substitute(s, "FIRST_DIRECTION", std::to_string(first_direction));
    const bool open = has_open_face(b);
    substitute(s, "INFLOW_BUFFER",
               open ? "layout(std430, binding = 2) readonly buffer Inflow { float inflow[]; };" : "");
    substitute(s, "PULL",
               open ? "from_outside ? inflow[i] : current[population(site_number(s), i)]"
                    : "current[population(site_number(s), i)]");
    substitute(s, "DENSITY_BUFFER",
               with_density ? "layout(std430, binding = 3) readonly buffer Density { float density[]; };" : "");
    substitute(
        s, "COLLIDE_CALL",
        with_density ? "    float d = density[site];\n    if (d != 0.0) collide(f, d);" : "    collide(f, 1.0);");
    if (!source_share.empty()) {
        std::ostringstream share;
        share.precision(9);
        for (int i = 0; i < D::q; ++i) share << (i ? ", " : "") << std::showpoint << source_share[std::size_t(i)];
        substitute(s, "SOURCE_BUFFER",
                   "layout(std430, binding = 4) readonly buffer Source { float source[]; };\nconst float SOURCE_SHARE[" +
                       std::to_string(D::q) + "] = float[](" + share.str() + ");");
        substitute(s, "SOURCE_CALL",
                   "    float strength = source[site];\n"
                   "    if (strength != 0.0)\n"
                   "        for (int i = FIRST; i < Q; ++i) f[i] += strength * SOURCE_SHARE[i];");
    } else {
        substitute(s, "SOURCE_BUFFER", "");
        substitute(s, "SOURCE_CALL", "");
    }
    substitute(s, "COLLIDE", collide);
    return s;
}

/// The collision's generated site update, as stream_collide_shader takes it.
template <Collision C>
std::string collide_function(const C& collision) {
    return glsl_function(codegen::record(collision));
}

template <Layout L, Collision C>
std::string stream_collide_shader(const C& collision, const Extents& e, const Boundaries& b, bool with_density) {
    return stream_collide_shader<L, typename C::descriptor>(collide_function(collision), leaves_rest_out<C> ? 1 : 0, e,
                                                            b, with_density);
}

}  // namespace lbl::glsl
