#pragma once
// Compiles GLSL with the glslang reference front end, so that a generated
// shader that does not compile fails with the generated source, line-numbered,
// and the compiler's log. Needs the glslang library (target glslang::glslang
// and glslang::glslang-default-resource-limits).
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>

#include "lbl/backend/gl/glsl_source.hpp"

namespace lbl::glsl {

enum class Stage { compute, fragment, vertex };

/// Throws ShaderError (numbered source and log) unless `source` compiles and links as an
/// OpenGL (not Vulkan) shader of the given stage.
inline void check_with_glslang(const std::string& source, Stage stage) {
    static std::once_flag once;
    std::call_once(once, [] { glslang::InitializeProcess(); });
    const EShLanguage language = stage == Stage::compute    ? EShLangCompute
                                 : stage == Stage::fragment ? EShLangFragment
                                                            : EShLangVertex;
    glslang::TShader shader(language);
    const char* text = source.c_str();
    shader.setStrings(&text, 1);
    shader.setEnvInput(glslang::EShSourceGlsl, language, glslang::EShClientOpenGL, 450);
    shader.setEnvClient(glslang::EShClientOpenGL, glslang::EShTargetOpenGL_450);
    const auto messages = static_cast<EShMessages>(EShMsgDefault);
    if (!shader.parse(GetDefaultResources(), 450, false, messages))
        throw ShaderError("generated GLSL does not compile:\n" + std::string(shader.getInfoLog()) + "\n" +
                          numbered(source));
    glslang::TProgram program;
    program.addShader(&shader);
    if (!program.link(messages))
        throw ShaderError("generated GLSL does not link:\n" + std::string(program.getInfoLog()) + "\n" +
                          numbered(source));
}

}  // namespace lbl::glsl
