#pragma once
// Shader source helpers shared by the glslang checks and the GL runtime.
#include <sstream>
#include <stdexcept>
#include <string>

namespace lbl::glsl {

/// The source with line numbers, as error messages show it.
inline std::string numbered(const std::string& source) {
    std::istringstream in(source);
    std::ostringstream out;
    std::string line;
    for (int n = 1; std::getline(in, line); ++n)
        out << (n < 10 ? "   " : n < 100 ? "  " : n < 1000 ? " " : "") << n << "  " << line << '\n';
    return out.str();
}

class ShaderError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace lbl::glsl
