#pragma once
// The symbolic value type: instantiating a collision's collide<V> with
// codegen::Expr records its arithmetic as an expression graph instead of
// computing it. A backend prints the graph in its language (the GLSL printer is
// backend/gl/emit.hpp); evaluate() runs it in double with the CPU's arithmetic.
// Coefficients arrive as literals, so generated code carries the scene's
// constants, not buffers.
//
// The graph is hash-consed (one node per distinct expression, so common
// subexpressions are shared) and folds the identities x*0, x*1, x+0, x-0 and
// operations on two literals. It is recorded on the thread's current Graph,
// set by a Recording scope.
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "lbl/collision/absorption.hpp"
#include "lbl/collision/collision.hpp"
#include "lbl/core/value.hpp"

namespace lbl::codegen {

enum class Op { literal, input, add, sub, mul, fma, exp };

struct Node {
    Op op;
    double value = 0.0;  // literal
    int input = -1;      // input slot
    int a = -1, b = -1, c = -1;
};

class Graph {
public:
    int add(const Node& n) {
        const auto key = std::make_tuple(static_cast<int>(n.op), n.value, n.input, n.a, n.b, n.c);
        if (auto it = index_.find(key); it != index_.end()) return it->second;
        nodes_.push_back(n);
        const int id = static_cast<int>(nodes_.size()) - 1;
        index_.emplace(key, id);
        return id;
    }
    [[nodiscard]] const Node& operator[](int id) const { return nodes_.at(static_cast<std::size_t>(id)); }
    [[nodiscard]] int size() const { return static_cast<int>(nodes_.size()); }

private:
    std::vector<Node> nodes_;
    std::map<std::tuple<int, double, int, int, int, int>, int> index_;
};

namespace detail {
inline thread_local Graph* current = nullptr;
inline Graph& graph() {
    if (!current) throw std::logic_error("codegen::Expr used outside a codegen::Recording scope");
    return *current;
}
}  // namespace detail

/// Makes `graph` the one that expressions built on this thread are recorded on.
class Recording {
public:
    explicit Recording(Graph& graph) : previous_(detail::current) { detail::current = &graph; }
    ~Recording() { detail::current = previous_; }
    Recording(const Recording&) = delete;
    Recording& operator=(const Recording&) = delete;

private:
    Graph* previous_;
};

class Expr {
public:
    Expr() : Expr(0.0) {}
    Expr(double literal) : id_(detail::graph().add({Op::literal, literal})) {}  // NOLINT: like a scalar
    static Expr input(int slot) { return from(detail::graph().add({Op::input, 0.0, slot})); }
    static Expr from(int id) {
        Expr e(0.0);
        e.id_ = id;
        return e;
    }

    [[nodiscard]] int id() const { return id_; }
    [[nodiscard]] const Node& node() const { return detail::graph()[id_]; }
    [[nodiscard]] bool is_literal(double v) const { return node().op == Op::literal && node().value == v; }
    [[nodiscard]] bool is_literal() const { return node().op == Op::literal; }

    friend Expr operator+(const Expr& x, const Expr& y) {
        if (x.is_literal() && y.is_literal()) return Expr(x.node().value + y.node().value);
        if (x.is_literal(0.0)) return y;
        if (y.is_literal(0.0)) return x;
        return from(detail::graph().add({Op::add, 0.0, -1, x.id_, y.id_}));
    }
    friend Expr operator-(const Expr& x, const Expr& y) {
        if (x.is_literal() && y.is_literal()) return Expr(x.node().value - y.node().value);
        if (y.is_literal(0.0)) return x;
        return from(detail::graph().add({Op::sub, 0.0, -1, x.id_, y.id_}));
    }
    friend Expr operator*(const Expr& x, const Expr& y) {
        if (x.is_literal() && y.is_literal()) return Expr(x.node().value * y.node().value);
        if (x.is_literal(0.0) || y.is_literal(0.0)) return Expr(0.0);
        if (x.is_literal(1.0)) return y;
        if (y.is_literal(1.0)) return x;
        return from(detail::graph().add({Op::mul, 0.0, -1, x.id_, y.id_}));
    }

private:
    int id_ = -1;
};

inline Expr fma(const Expr& x, const Expr& y, const Expr& z) {
    if (x.is_literal(0.0) || y.is_literal(0.0)) return z;
    if (z.is_literal(0.0)) return x * y;
    return Expr::from(detail::graph().add({Op::fma, 0.0, -1, x.id(), y.id(), z.id()}));
}

inline Expr exp(const Expr& x) {
    if (x.is_literal()) return Expr(std::exp(x.node().value));
    return Expr::from(detail::graph().add({Op::exp, 0.0, -1, x.id()}));
}

}  // namespace lbl::codegen

namespace lbl {

template <>
struct value_traits<codegen::Expr> {
    using scalar_type = double;  // coefficients are recorded in full precision, printed as literals
    static constexpr int lanes = 1;
    static codegen::Expr constant(double c) { return codegen::Expr(c); }
    static codegen::Expr fma(const codegen::Expr& a, const codegen::Expr& b, const codegen::Expr& c) {
        return codegen::fma(a, b, c);
    }
    static codegen::Expr exp(const codegen::Expr& x) { return codegen::exp(x); }
};

}  // namespace lbl

namespace lbl::codegen {

/// The recorded site update of a collision: its graph, the q output nodes and the input slots
/// (0 .. q-1 the populations, q the density).
template <int Q>
struct SiteUpdate {
    Graph graph;
    std::array<int, Q> outputs{};
};

/// Runs the collision once on q symbolic populations and the symbolic density. A collision that
/// leaves the rest direction out is recorded with f_0 = 0, so its rest terms fold away as they do
/// on the CPU.
template <Collision C>
SiteUpdate<C::descriptor::q> record(const C& collision) {
    constexpr int q = C::descriptor::q;
    SiteUpdate<q> update;
    Recording recording(update.graph);
    std::array<Expr, q> f;
    for (int i = 0; i < q; ++i) f[i] = i == 0 && leaves_rest_out<C> ? Expr(0.0) : Expr::input(i);
    collision.collide(f, Expr::input(q));
    for (int i = 0; i < q; ++i) update.outputs[i] = f[i].id();
    return update;
}

/// Evaluates a recorded update in double with the CPU's arithmetic (lbl::fma): the check that
/// the graph is the CPU kernel's computation.
template <int Q>
std::array<double, Q> evaluate(const SiteUpdate<Q>& update, const std::type_identity_t<std::array<double, Q>>& f,
                               double density) {
    std::vector<double> value(static_cast<std::size_t>(update.graph.size()));
    for (int id = 0; id < update.graph.size(); ++id) {
        const Node& n = update.graph[id];
        auto v = [&](int k) { return value[static_cast<std::size_t>(k)]; };
        double& out = value[static_cast<std::size_t>(id)];
        switch (n.op) {
            case Op::literal: out = n.value; break;
            case Op::input: out = n.input < Q ? f[static_cast<std::size_t>(n.input)] : density; break;
            case Op::add: out = v(n.a) + v(n.b); break;
            case Op::sub: out = v(n.a) - v(n.b); break;
            case Op::mul: out = v(n.a) * v(n.b); break;
            case Op::fma: out = lbl::fma(v(n.a), v(n.b), v(n.c)); break;
            case Op::exp: out = std::exp(v(n.a)); break;
        }
    }
    std::array<double, Q> result;
    for (int i = 0; i < Q; ++i) result[i] = value[static_cast<std::size_t>(update.outputs[i])];
    return result;
}

}  // namespace lbl::codegen
