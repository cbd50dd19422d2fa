#pragma once
// Symbolic integers and booleans, for index arithmetic written once as a
// template over an integer type: instantiated with std::size_t or long long it
// computes (the CPU kernel, the host side of the GPU buffers); instantiated with
// codegen::Int it records an expression tree, which a backend prints (the GLSL
// printer is backend/gl/emit.hpp).
//
// The generated code's integers have 32 bits, signed or unsigned, as GLSL's int
// and uint. A literal takes the type of the operand it meets; a signed operand
// that meets an unsigned one is converted, as C++ converts it. Operations on
// literals fold, and so do x + 0, x - 0, x * 1, x * 0, x / 1, x % 1 and the
// logic and selects of a literal boolean, so a periodic face leaves no code.
// evaluate() computes a tree with 32-bit arithmetic and refuses what GLSL leaves
// undefined (signed overflow, % of a negative operand, division by zero), so a
// test can run the recorded arithmetic on the CPU too.
//
// Unlike codegen::Expr's graph, the trees are not hash-consed: index arithmetic
// is a handful of operations, and a printer names a node used twice.
#include <climits>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace lbl::codegen {

/// The type of an expression in the generated code; `literal` is an integer constant not yet typed.
enum class Type { literal, int32, uint32, boolean };

enum class IntOp {
    literal,
    variable,
    convert,
    add,
    sub,
    mul,
    div,
    mod,
    less,
    less_equal,
    greater,
    greater_equal,
    equal,
    not_equal,
    logical_and,
    logical_or,
    logical_not,
    select,
};

struct IntNode {
    IntOp op;
    Type type;
    long long value = 0;                           // literal (0 or 1 for a boolean)
    std::string name{};                            // variable: its name in the generated code
    std::shared_ptr<const IntNode> a{}, b{}, c{};  // operands; of a select: condition, if true, if false
};
using IntNodePtr = std::shared_ptr<const IntNode>;

namespace detail {

inline IntNodePtr node(IntNode n) { return std::make_shared<const IntNode>(std::move(n)); }
inline bool is_literal(const IntNodePtr& n) { return n->op == IntOp::literal; }
inline bool is_literal(const IntNodePtr& n, long long v) { return is_literal(n) && n->value == v; }

inline long long require_int32(long long v) {
    if (v < INT32_MIN || v > INT32_MAX)
        throw std::overflow_error(std::to_string(v) + " overflows a 32-bit signed integer");
    return v;
}

/// v as a value of `type`: unsigned values wrap modulo 2^32, signed ones must fit.
inline long long as_type(long long v, Type type) {
    if (type == Type::uint32) return static_cast<long long>(static_cast<std::uint32_t>(v));
    if (type == Type::int32) return require_int32(v);
    return v;
}

/// x * y, refused where it leaves the range of long long (literals are not yet 32 bits).
inline long long checked_product(long long x, long long y) {
    if (x != 0 && (y > LLONG_MAX / (x < 0 ? -x : x) || y < -(LLONG_MAX / (x < 0 ? -x : x))))
        throw std::overflow_error(std::to_string(x) + " * " + std::to_string(y) + " overflows");
    return x * y;
}

/// One operation on values of `type` (the operands' type; a comparison's result is 0 or 1).
inline long long apply(IntOp op, Type type, long long x, long long y) {
    if ((op == IntOp::div || op == IntOp::mod) && y == 0) throw std::domain_error("integer division by zero");
    if (op == IntOp::mod && type != Type::uint32 && (x < 0 || y < 0))
        throw std::domain_error("% of a negative operand (undefined in GLSL): " + std::to_string(x) + " % " +
                                std::to_string(y));
    if (type == Type::uint32 && (op == IntOp::add || op == IntOp::sub || op == IntOp::mul)) {
        const auto ux = static_cast<std::uint64_t>(x), uy = static_cast<std::uint64_t>(y);
        const std::uint64_t r = op == IntOp::add ? ux + uy : op == IntOp::sub ? ux - uy : ux * uy;
        return static_cast<long long>(static_cast<std::uint32_t>(r));
    }
    switch (op) {
        case IntOp::add: return as_type(x + y, type);
        case IntOp::sub: return as_type(x - y, type);
        case IntOp::mul: return as_type(checked_product(x, y), type);
        case IntOp::div: return as_type(x / y, type);
        case IntOp::mod: return as_type(x % y, type);
        case IntOp::less: return x < y;
        case IntOp::less_equal: return x <= y;
        case IntOp::greater: return x > y;
        case IntOp::greater_equal: return x >= y;
        case IntOp::equal: return x == y;
        case IntOp::not_equal: return x != y;
        case IntOp::logical_and: return x && y;
        case IntOp::logical_or: return x || y;
        default: throw std::logic_error("not a binary operation");
    }
}

/// The type two integer operands are computed in.
inline Type common_type(Type x, Type y) {
    if (x == Type::literal) return y;
    if (y == Type::literal || x == y) return x;
    return Type::uint32;  // signed meets unsigned
}

}  // namespace detail

/// n as a value of `type` (a literal is typed, a signed value converted).
inline IntNodePtr converted(const IntNodePtr& n, Type type) {
    if (n->type == type || type == Type::literal) return n;
    if (detail::is_literal(n)) {
        if (type == Type::uint32 && n->value < 0)
            throw std::logic_error("the negative literal " + std::to_string(n->value) + " as an unsigned integer");
        return detail::node({IntOp::literal, type, detail::as_type(n->value, type)});
    }
    return detail::node({IntOp::convert, type, 0, {}, n});
}

/// A symbolic integer: a literal, a named variable of the generated code, or an operation on them.
class Int {
public:
    Int() : Int(0LL) {}
    Int(long long literal)  // NOLINT: implicit, like an integer
        : node_(detail::node({IntOp::literal, Type::literal, literal})) {}
    static Int variable(std::string name, Type type) {
        if (type != Type::int32 && type != Type::uint32)
            throw std::logic_error("an integer variable is int32 or uint32");
        return Int(detail::node({IntOp::variable, type, 0, std::move(name)}));
    }
    static Int from(IntNodePtr node) { return Int(std::move(node)); }

    [[nodiscard]] const IntNodePtr& node() const { return node_; }
    [[nodiscard]] Type type() const { return node_->type; }

    friend Int operator+(const Int& x, const Int& y) { return arithmetic(IntOp::add, x, y); }
    friend Int operator-(const Int& x, const Int& y) { return arithmetic(IntOp::sub, x, y); }
    friend Int operator*(const Int& x, const Int& y) { return arithmetic(IntOp::mul, x, y); }
    friend Int operator/(const Int& x, const Int& y) { return arithmetic(IntOp::div, x, y); }
    friend Int operator%(const Int& x, const Int& y) { return arithmetic(IntOp::mod, x, y); }

private:
    explicit Int(IntNodePtr node) : node_(std::move(node)) {}

    static Int arithmetic(IntOp op, const Int& x, const Int& y) {
        using detail::is_literal;
        const Type type = detail::common_type(x.type(), y.type());
        const IntNodePtr a = converted(x.node_, type), b = converted(y.node_, type);
        if (is_literal(a) && is_literal(b))
            return Int(detail::node({IntOp::literal, type, detail::apply(op, type, a->value, b->value)}));
        const auto zero = [&] { return Int(converted(Int(0LL).node_, type)); };
        switch (op) {
            case IntOp::add:
                if (is_literal(a, 0)) return Int(b);
                if (is_literal(b, 0)) return Int(a);
                break;
            case IntOp::sub:
                if (is_literal(b, 0)) return Int(a);
                break;
            case IntOp::mul:
                if (is_literal(a, 0) || is_literal(b, 0)) return zero();
                if (is_literal(a, 1)) return Int(b);
                if (is_literal(b, 1)) return Int(a);
                break;
            case IntOp::div:
                if (is_literal(b, 1)) return Int(a);
                break;
            case IntOp::mod:
                if (is_literal(b, 1)) return zero();
                break;
            default: break;
        }
        return Int(detail::node({op, type, 0, {}, a, b}));
    }

    IntNodePtr node_;
};

/// A symbolic boolean: a literal, a comparison of integers, or logic on booleans.
class Bool {
public:
    Bool(bool literal)  // NOLINT: implicit, like a bool
        : node_(detail::node({IntOp::literal, Type::boolean, literal ? 1 : 0})) {}
    static Bool from(IntNodePtr node) { return Bool(std::move(node)); }

    [[nodiscard]] const IntNodePtr& node() const { return node_; }

    friend Bool operator&&(const Bool& x, const Bool& y) {
        if (detail::is_literal(x.node_)) return x.node_->value ? y : x;
        if (detail::is_literal(y.node_)) return y.node_->value ? x : y;
        return Bool(detail::node({IntOp::logical_and, Type::boolean, 0, {}, x.node_, y.node_}));
    }
    friend Bool operator||(const Bool& x, const Bool& y) {
        if (detail::is_literal(x.node_)) return x.node_->value ? x : y;
        if (detail::is_literal(y.node_)) return y.node_->value ? y : x;
        return Bool(detail::node({IntOp::logical_or, Type::boolean, 0, {}, x.node_, y.node_}));
    }
    friend Bool operator!(const Bool& x) {
        if (detail::is_literal(x.node_)) return Bool(x.node_->value == 0);
        return Bool(detail::node({IntOp::logical_not, Type::boolean, 0, {}, x.node_}));
    }

private:
    explicit Bool(IntNodePtr node) : node_(std::move(node)) {}

    IntNodePtr node_;
};

namespace detail {

inline Bool comparison(IntOp op, const Int& x, const Int& y) {
    const Type type = common_type(x.type(), y.type());
    const IntNodePtr a = converted(x.node(), type), b = converted(y.node(), type);
    if (is_literal(a) && is_literal(b)) return Bool(apply(op, type, a->value, b->value) != 0);
    return Bool::from(node({op, Type::boolean, 0, {}, a, b}));
}

}  // namespace detail

inline Bool operator<(const Int& x, const Int& y) { return detail::comparison(IntOp::less, x, y); }
inline Bool operator<=(const Int& x, const Int& y) { return detail::comparison(IntOp::less_equal, x, y); }
inline Bool operator>(const Int& x, const Int& y) { return detail::comparison(IntOp::greater, x, y); }
inline Bool operator>=(const Int& x, const Int& y) { return detail::comparison(IntOp::greater_equal, x, y); }
inline Bool operator==(const Int& x, const Int& y) { return detail::comparison(IntOp::equal, x, y); }
inline Bool operator!=(const Int& x, const Int& y) { return detail::comparison(IntOp::not_equal, x, y); }

/// condition ? x : y, with both computed (the generated code's ?: of integers, a select).
inline Int select(const Bool& condition, const Int& x, const Int& y) {
    if (detail::is_literal(condition.node())) return condition.node()->value ? x : y;
    const Type type = detail::common_type(x.type(), y.type());
    return Int::from(detail::node(
        {IntOp::select, type, 0, {}, condition.node(), converted(x.node(), type), converted(y.node(), type)}));
}

/// x as an unsigned integer (GLSL's uint(x)); a literal stays a literal.
inline Int as_unsigned(const Int& x) { return Int::from(converted(x.node(), Type::uint32)); }

/// x as a signed integer (GLSL's int(x)); a literal stays a literal.
inline Int as_signed(const Int& x) {
    if (x.type() == Type::int32) return x;
    if (detail::is_literal(x.node()))
        return Int::from(detail::node({IntOp::literal, Type::int32, detail::require_int32(x.node()->value)}));
    return Int::from(detail::node({IntOp::convert, Type::int32, 0, {}, x.node()}));
}

/// Values of the variables a tree names.
using Bindings = std::map<std::string, long long>;

/// Computes a tree as the generated code does (32-bit integers); throws where that is undefined
/// or a variable has no binding or a value outside its type.
inline long long evaluate(const IntNodePtr& n, const Bindings& variables) {
    switch (n->op) {
        case IntOp::literal: return n->value;
        case IntOp::variable: {
            const auto it = variables.find(n->name);
            if (it == variables.end()) throw std::invalid_argument("no value for the variable " + n->name);
            const long long v = it->second;
            const bool fits = n->type == Type::uint32 ? v >= 0 && v <= UINT32_MAX : v >= INT32_MIN && v <= INT32_MAX;
            if (!fits) throw std::invalid_argument(n->name + " = " + std::to_string(v) + " is outside its type");
            return v;
        }
        case IntOp::convert: {
            const long long v = evaluate(n->a, variables);
            return n->type == Type::int32 ? static_cast<std::int32_t>(static_cast<std::uint32_t>(v))
                                          : detail::as_type(v, n->type);
        }
        case IntOp::logical_not: return evaluate(n->a, variables) == 0;
        case IntOp::logical_and: return evaluate(n->a, variables) && evaluate(n->b, variables);
        case IntOp::logical_or: return evaluate(n->a, variables) || evaluate(n->b, variables);
        case IntOp::select: return evaluate(n->a, variables) ? evaluate(n->b, variables) : evaluate(n->c, variables);
        default: return detail::apply(n->op, n->a->type, evaluate(n->a, variables), evaluate(n->b, variables));
    }
}
inline long long evaluate(const Int& x, const Bindings& variables) { return evaluate(x.node(), variables); }
inline bool evaluate(const Bool& x, const Bindings& variables) { return evaluate(x.node(), variables) != 0; }

}  // namespace lbl::codegen
