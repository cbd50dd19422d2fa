#pragma once
// The GLSL printer of the symbolic types (lbl/codegen/). A collision's site
// update, recorded by running the same collide<V> the CPU kernels run with
// V = codegen::Expr, becomes
//
//   void collide(inout float f[q], float density)
//
// Each recorded operation reachable from the outputs becomes one statement;
// shared subexpressions are computed once; coefficients are float literals;
// only the populations the update reads are read, only those it changes written.
//
// Index arithmetic recorded with codegen::Int and codegen::Bool becomes a GLSL
// function of int, uint and bool (integer_function), a node used twice
// computed once.
#include <charconv>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lbl/codegen/expression.hpp"
#include "lbl/codegen/integer.hpp"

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

/// One result of a generated integer function: `return`, or the out parameter (or component) it
/// is stored in, with the GLSL type it has there.
struct IntResult {
    std::string target;
    codegen::IntNodePtr value;
    codegen::Type type;

    IntResult(std::string target_, const codegen::Int& value_, codegen::Type type_)
        : target(std::move(target_)), value(value_.node()), type(type_) {}
    IntResult(std::string target_, const codegen::Bool& value_)
        : target(std::move(target_)), value(value_.node()), type(codegen::Type::boolean) {}
};

namespace detail {

inline std::string type_name(codegen::Type type) {
    switch (type) {
        case codegen::Type::uint32: return "uint";
        case codegen::Type::boolean: return "bool";
        default: return "int";
    }
}

// GLSL's precedence, highest first; a literal, a name or a conversion is a primary expression.
inline int precedence(codegen::IntOp op) {
    using codegen::IntOp;
    switch (op) {
        case IntOp::logical_not: return 8;
        case IntOp::mul:
        case IntOp::div:
        case IntOp::mod: return 7;
        case IntOp::add:
        case IntOp::sub: return 6;
        case IntOp::less:
        case IntOp::less_equal:
        case IntOp::greater:
        case IntOp::greater_equal: return 5;
        case IntOp::equal:
        case IntOp::not_equal: return 4;
        case IntOp::logical_and: return 3;
        case IntOp::logical_or: return 2;
        case IntOp::select: return 1;
        default: return 9;
    }
}

inline std::string_view symbol(codegen::IntOp op) {
    using codegen::IntOp;
    switch (op) {
        case IntOp::add: return "+";
        case IntOp::sub: return "-";
        case IntOp::mul: return "*";
        case IntOp::div: return "/";
        case IntOp::mod: return "%";
        case IntOp::less: return "<";
        case IntOp::less_equal: return "<=";
        case IntOp::greater: return ">";
        case IntOp::greater_equal: return ">=";
        case IntOp::equal: return "==";
        case IntOp::not_equal: return "!=";
        case IntOp::logical_and: return "&&";
        case IntOp::logical_or: return "||";
        default: return "?";
    }
}

/// Prints integer trees; nodes in `names` (temporaries) are printed by name.
struct IntPrinter {
    const std::map<const codegen::IntNode*, std::string>& names;

    [[nodiscard]] std::string operator()(const codegen::IntNodePtr& n) const {
        using codegen::IntOp;
        if (const auto it = names.find(n.get()); it != names.end()) return it->second;
        switch (n->op) {
            case IntOp::literal: {
                if (n->type == codegen::Type::boolean) return n->value ? "true" : "false";
                std::string text = std::to_string(n->value);
                if (n->type == codegen::Type::uint32) text += 'u';
                return n->value < 0 ? parenthesised(text) : text;
            }
            case IntOp::variable: return n->name;
            case IntOp::convert: return type_name(n->type) + parenthesised((*this)(n->a));
            case IntOp::logical_not: {
                std::string text(1, '!');
                text += operand(n->a, precedence(n->op), false);
                return text;
            }
            case IntOp::select:  // a select among the operands is parenthesised, for the reader
                return operand(n->a, precedence(n->op), false) + " ? " + operand(n->b, precedence(n->op), true) +
                       " : " + operand(n->c, precedence(n->op), true);
            default:
                return operand(n->a, precedence(n->op), false) + " " + std::string(symbol(n->op)) + " " +
                       operand(n->b, precedence(n->op), true);
        }
    }

    // GLSL's binary operators group from the left: a right operand of equal precedence needs
    // parentheses, except under && and ||, which are associative.
    [[nodiscard]] std::string operand(const codegen::IntNodePtr& n, int parent, bool right) const {
        const int own = names.count(n.get()) ? 9 : precedence(n->op);
        const bool associative = n->op == codegen::IntOp::logical_and || n->op == codegen::IntOp::logical_or;
        const std::string text = (*this)(n);
        return own < parent || (right && own == parent && !associative) ? parenthesised(text) : text;
    }

    static std::string parenthesised(const std::string& text) {
        std::string out(1, '(');
        out += text;
        out += ')';
        return out;
    }
};

}  // namespace detail

/// GLSL text of a symbolic integer or boolean.
inline std::string expression(const codegen::IntNodePtr& value) {
    const std::map<const codegen::IntNode*, std::string> none;
    return detail::IntPrinter{none}(value);
}
inline std::string expression(const codegen::Int& value) { return expression(value.node()); }
inline std::string expression(const codegen::Bool& value) { return expression(value.node()); }

/// GLSL source of the function `signature` computing `results` in order ("return" last, if at all).
/// Each value is converted to its result's type; a node used more than once is computed once,
/// into a temporary.
inline std::string integer_function(std::string_view signature, const std::vector<IntResult>& results) {
    std::vector<codegen::IntNodePtr> values;
    for (const IntResult& r : results) values.push_back(converted(r.value, r.type));
    std::map<const codegen::IntNode*, int> uses;
    std::vector<codegen::IntNodePtr> operands_first;
    auto visit = [&](auto& self, const codegen::IntNodePtr& n) -> void {
        if (uses[n.get()]++ > 0) return;
        for (const auto& operand : {n->a, n->b, n->c})
            if (operand) self(self, operand);
        operands_first.push_back(n);
    };
    for (const auto& v : values) visit(visit, v);

    std::map<const codegen::IntNode*, std::string> names;
    const detail::IntPrinter print{names};
    std::ostringstream s;
    s << signature << " {\n";
    for (const auto& n : operands_first) {
        const bool leaf = n->op == codegen::IntOp::literal || n->op == codegen::IntOp::variable;
        if (leaf || uses[n.get()] < 2) continue;
        std::string name(1, 't');
        name += std::to_string(names.size());
        s << "    " << detail::type_name(n->type) << " " << name << " = " << print(n) << ";\n";
        names.emplace(n.get(), name);
    }
    for (std::size_t k = 0; k < results.size(); ++k) {
        if (results[k].target == "return") s << "    return " << print(values[k]) << ";\n";
        else s << "    " << results[k].target << " = " << print(values[k]) << ";\n";
    }
    s << "}\n";
    return s.str();
}

}  // namespace lbl::glsl
