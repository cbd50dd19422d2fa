#pragma once
// The GLSL printer of the symbolic types (lbl/codegen/): a collision's site
// update, recorded by running the same collide<V> the CPU kernels run with
// V = codegen::Expr, becomes
//
//   void collide(inout float f[q], float density)
//
// Each recorded operation reachable from the outputs becomes one statement;
// shared subexpressions are computed once; coefficients are float literals;
// only the populations the update reads are read, only those it changes written.
#include <charconv>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "lbl/codegen/expression.hpp"

namespace lbl::glsl {

/// A float literal GLSL reads back as the same float: nine significant digits, always a '.' or 'e'.
inline std::string float_literal(double v) {
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, static_cast<float>(v), std::chars_format::general, 9);
    std::string s(buffer, r.ptr);
    if (s.find_first_of(".en") == std::string::npos) s += ".0";
    return s;
}

/// GLSL source of `void <name>(inout float f[q], float density)`.
template <int Q>
std::string glsl_function(const codegen::SiteUpdate<Q>& update, std::string_view name = "collide") {
    using codegen::Node, codegen::Op;
    const codegen::Graph& g = update.graph;
    auto is_own_input = [&](int i) {  // f[i] left as it was: nothing to write
        const Node& n = g[update.outputs[i]];
        return n.op == Op::input && n.input == i;
    };
    std::vector<char> used(static_cast<std::size_t>(g.size()), 0);
    for (int i = 0; i < Q; ++i)
        if (!is_own_input(i)) used[static_cast<std::size_t>(update.outputs[i])] = 1;
    for (int id = g.size() - 1; id >= 0; --id) {  // operands always precede their users
        if (!used[static_cast<std::size_t>(id)]) continue;
        for (int k : {g[id].a, g[id].b, g[id].c})
            if (k >= 0) used[static_cast<std::size_t>(k)] = 1;
    }
    auto ref = [&](int id) -> std::string {
        const Node& n = g[id];
        if (n.op == Op::literal) return float_literal(n.value);
        if (n.op == Op::input && n.input == Q) return "density";
        std::string name(1, n.op == Op::input ? 'f' : 't');
        name += std::to_string(n.op == Op::input ? n.input : id);
        return name;
    };
    std::ostringstream s;
    s << "void " << name << "(inout float f[" << Q << "], float density) {\n";
    for (int id = 0; id < g.size(); ++id)
        if (used[static_cast<std::size_t>(id)] && g[id].op == Op::input && g[id].input < Q)
            s << "    float f" << g[id].input << " = f[" << g[id].input << "];\n";
    for (int id = 0; id < g.size(); ++id) {
        const Node& n = g[id];
        if (!used[static_cast<std::size_t>(id)] || n.op == Op::literal || n.op == Op::input) continue;
        // precise: the driver may neither reassociate nor fuse, so the shader rounds as the CPU
        // kernel does (no implicit contraction) and the compensated sums keep their error terms.
        s << "    precise float t" << id << " = ";
        switch (n.op) {
            case Op::add: s << ref(n.a) << " + " << ref(n.b); break;
            case Op::sub: s << ref(n.a) << " - " << ref(n.b); break;
            case Op::mul: s << ref(n.a) << " * " << ref(n.b); break;
            case Op::fma: s << "fma(" << ref(n.a) << ", " << ref(n.b) << ", " << ref(n.c) << ")"; break;
            case Op::exp: s << "exp(" << ref(n.a) << ")"; break;
            default: break;
        }
        s << ";\n";
    }
    for (int i = 0; i < Q; ++i)
        if (!is_own_input(i)) s << "    f[" << i << "] = " << ref(update.outputs[i]) << ";\n";
    s << "}\n";
    return s.str();
}

}  // namespace lbl::glsl
