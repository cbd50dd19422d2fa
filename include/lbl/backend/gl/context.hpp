#pragma once
// A headless OpenGL 4.3+ context for compute shaders, and the few GL objects
// the GPU path uses: programs, shader storage buffers, dispatch and readback.
// The context comes from OSMesa (Mesa's llvmpipe: GL 4.5 core on any CPU).
// Needs the lbl::gl target (OSMesa).
#include <chrono>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <GL/glcorearb.h>
#include <GL/osmesa.h>

#include "lbl/backend/gl/glsl_source.hpp"

namespace lbl::gl {

/// No usable GL: what was found, and what to do instead.
class Unavailable : public std::runtime_error {
public:
    explicit Unavailable(const std::string& what)
        : std::runtime_error(what + " (the CPU backend needs no GL: --backend cpu)") {}
};

/// The GL entry points the GPU path calls, loaded from the context.
struct Functions {
#define LBL_GL_FUNCTIONS(X)                                                                                  \
    X(PFNGLGETSTRINGPROC, GetString) X(PFNGLGETINTEGERVPROC, GetIntegerv) X(PFNGLGETERRORPROC, GetError)    \
    X(PFNGLCREATESHADERPROC, CreateShader) X(PFNGLSHADERSOURCEPROC, ShaderSource)                          \
    X(PFNGLCOMPILESHADERPROC, CompileShader) X(PFNGLGETSHADERIVPROC, GetShaderiv)                          \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog) X(PFNGLDELETESHADERPROC, DeleteShader)                  \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram) X(PFNGLATTACHSHADERPROC, AttachShader)                        \
    X(PFNGLLINKPROGRAMPROC, LinkProgram) X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                            \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog) X(PFNGLDELETEPROGRAMPROC, DeleteProgram)              \
    X(PFNGLUSEPROGRAMPROC, UseProgram) X(PFNGLGENBUFFERSPROC, GenBuffers)                                  \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers) X(PFNGLBINDBUFFERPROC, BindBuffer)                            \
    X(PFNGLBUFFERDATAPROC, BufferData) X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                            \
    X(PFNGLGETBUFFERSUBDATAPROC, GetBufferSubData)                      \
    X(PFNGLBINDBUFFERBASEPROC, BindBufferBase) X(PFNGLDISPATCHCOMPUTEPROC, DispatchCompute)                \
    X(PFNGLMEMORYBARRIERPROC, MemoryBarrier) X(PFNGLFINISHPROC, Finish)
#define LBL_GL_DECLARE(type, name) type name = nullptr;
    LBL_GL_FUNCTIONS(LBL_GL_DECLARE)
#undef LBL_GL_DECLARE

    template <class Loader>
    void load(Loader get) {
#define LBL_GL_LOAD(type, name)                                                                   \
    name = reinterpret_cast<type>(get("gl" #name));                                             \
    if (!name) throw Unavailable("the GL implementation has no gl" #name);
        LBL_GL_FUNCTIONS(LBL_GL_LOAD)
#undef LBL_GL_LOAD
    }
};

/// An OSMesa GL 4.5 core context, current on the thread that created it.
class Context {
public:
    static Context osmesa() { return Context(); }

    Context(Context&& other) noexcept { *this = std::move(other); }
    Context& operator=(Context&& other) noexcept {
        std::swap(context_, other.context_);
        std::swap(surface_, other.surface_);
        std::swap(gl_, other.gl_);
        std::swap(version_, other.version_);
        std::swap(renderer_, other.renderer_);
        std::swap(max_storage_block_, other.max_storage_block_);
        return *this;
    }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    ~Context() {
        if (context_) OSMesaDestroyContext(context_);
    }

    [[nodiscard]] const Functions& gl() const { return gl_; }
    [[nodiscard]] const std::string& version() const { return version_; }
    [[nodiscard]] const std::string& renderer() const { return renderer_; }
    /// GL_MAX_SHADER_STORAGE_BLOCK_SIZE: the largest buffer one shader can address, in bytes.
    [[nodiscard]] long long max_storage_block() const { return max_storage_block_; }

private:
    Context() {
        const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE,
                                  OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 4,
                                  OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
        context_ = OSMesaCreateContextAttribs(attributes, nullptr);
        if (!context_) throw Unavailable("OSMesa could not create an OpenGL 4.5 core context");
        surface_.resize(4 * 4 * 4);
        if (!OSMesaMakeCurrent(context_, surface_.data(), GL_UNSIGNED_BYTE, 4, 4))
            throw Unavailable("OSMesa could not make its context current");
        gl_.load([](const char* name) { return OSMesaGetProcAddress(name); });
        version_ = reinterpret_cast<const char*>(gl_.GetString(GL_VERSION));
        renderer_ = reinterpret_cast<const char*>(gl_.GetString(GL_RENDERER));
        GLint major = 0, minor = 0, block = 0;
        gl_.GetIntegerv(GL_MAJOR_VERSION, &major);
        gl_.GetIntegerv(GL_MINOR_VERSION, &minor);
        if (major < 4 || (major == 4 && minor < 3))
            throw Unavailable("OpenGL " + version_ + " on " + renderer_ + " has no compute shaders (needs 4.3)");
        gl_.GetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
        max_storage_block_ = block;
    }

    OSMesaContext context_ = nullptr;
    std::vector<unsigned char> surface_;
    Functions gl_;
    std::string version_, renderer_;
    long long max_storage_block_ = 0;
};

/// A linked compute program. Compile and link errors throw ShaderError with the driver's log
/// and the line-numbered source.
class ComputeProgram {
public:
    ComputeProgram(const Context& context, const std::string& source) : gl_(&context.gl()) {
        const GLuint shader = gl_->CreateShader(GL_COMPUTE_SHADER);
        const char* text = source.c_str();
        gl_->ShaderSource(shader, 1, &text, nullptr);
        gl_->CompileShader(shader);
        GLint ok = 0;
        gl_->GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
        if (!ok) {
            const std::string log = shader_log(shader);
            gl_->DeleteShader(shader);
            throw glsl::ShaderError("the GL driver did not compile the generated shader:\n" + log + "\n" +
                                    glsl::numbered(source));
        }
        program_ = gl_->CreateProgram();
        gl_->AttachShader(program_, shader);
        gl_->LinkProgram(program_);
        gl_->DeleteShader(shader);
        gl_->GetProgramiv(program_, GL_LINK_STATUS, &ok);
        if (!ok) {
            GLchar log[4096] = {};
            gl_->GetProgramInfoLog(program_, sizeof log, nullptr, log);
            gl_->DeleteProgram(program_);
            throw glsl::ShaderError("the GL driver did not link the generated shader:\n" + std::string(log) + "\n" +
                                    glsl::numbered(source));
        }
    }
    ComputeProgram(const ComputeProgram&) = delete;
    ComputeProgram& operator=(const ComputeProgram&) = delete;
    ~ComputeProgram() { gl_->DeleteProgram(program_); }

    /// Runs groups_x work groups; their writes are visible to the next dispatch and to reads.
    void dispatch(unsigned groups_x) const {
        gl_->UseProgram(program_);
        gl_->DispatchCompute(groups_x, 1, 1);
        gl_->MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    }
    void finish() const { gl_->Finish(); }

private:
    std::string shader_log(GLuint shader) const {
        GLchar log[4096] = {};
        gl_->GetShaderInfoLog(shader, sizeof log, nullptr, log);
        return log;
    }
    const Functions* gl_;
    GLuint program_ = 0;
};

/// A shader storage buffer of floats bound to a binding point.
class StorageBuffer {
public:
    StorageBuffer(const Context& context, std::span<const float> data) : gl_(&context.gl()), size_(data.size()) {
        const long long bytes = static_cast<long long>(data.size_bytes());
        if (bytes > context.max_storage_block())
            throw std::invalid_argument("a buffer of " + std::to_string(bytes) + " bytes exceeds the GL limit of " +
                                        std::to_string(context.max_storage_block()) +
                                        " bytes per storage buffer (" + context.renderer() + ")");
        gl_->GenBuffers(1, &buffer_);
        gl_->BindBuffer(GL_SHADER_STORAGE_BUFFER, buffer_);
        gl_->BufferData(GL_SHADER_STORAGE_BUFFER, bytes, data.data(), GL_DYNAMIC_COPY);
    }
    StorageBuffer(const StorageBuffer&) = delete;
    StorageBuffer& operator=(const StorageBuffer&) = delete;
    ~StorageBuffer() { gl_->DeleteBuffers(1, &buffer_); }

    void bind(unsigned binding) const { gl_->BindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, buffer_); }
    void write(std::span<const float> data) const {
        if (data.size() != size_) throw std::invalid_argument("buffer write of the wrong size");
        gl_->BindBuffer(GL_SHADER_STORAGE_BUFFER, buffer_);
        gl_->BufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(data.size_bytes()), data.data());
    }
    [[nodiscard]] std::vector<float> read() const {
        std::vector<float> out(size_);
        gl_->BindBuffer(GL_SHADER_STORAGE_BUFFER, buffer_);
        gl_->GetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(size_ * sizeof(float)), out.data());
        return out;
    }

private:
    const Functions* gl_;
    GLuint buffer_ = 0;
    std::size_t size_;
};

}  // namespace lbl::gl
