#pragma once
// A headless OpenGL 4.3+ context for compute shaders, and the few GL objects
// the GPU path uses: programs, shader storage buffers, dispatch and readback.
// The context comes from OSMesa (Mesa's llvmpipe: GL 4.5 core on any CPU), or
// from EGL's device platform (headless; a hardware device, an NVIDIA GPU say,
// is preferred to Mesa's software one). Needs the lbl::gl target.
#include <chrono>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <GL/glcorearb.h>
#include <GL/osmesa.h>
#if LBL_GL_WITH_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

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
// The list keeps its two-column layout.
// clang-format off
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
    X(PFNGLMEMORYBARRIERPROC, MemoryBarrier) X(PFNGLFINISHPROC, Finish)                                   \
    X(PFNGLGENTEXTURESPROC, GenTextures) X(PFNGLDELETETEXTURESPROC, DeleteTextures)                       \
    X(PFNGLBINDTEXTUREPROC, BindTexture) X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri) X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
    X(PFNGLGETTEXIMAGEPROC, GetTexImage) X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                     \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers) X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)       \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                                                \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                                            \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays) X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)       \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray) X(PFNGLDRAWARRAYSPROC, DrawArrays)                       \
    X(PFNGLVIEWPORTPROC, Viewport)
// clang-format on
#define LBL_GL_DECLARE(type, name) type name = nullptr;
    LBL_GL_FUNCTIONS(LBL_GL_DECLARE)
#undef LBL_GL_DECLARE

    template <class Loader>
    void load(Loader get) {
#define LBL_GL_LOAD(type, name)                     \
    name = reinterpret_cast<type>(get("gl" #name)); \
    if (!name) throw Unavailable("the GL implementation has no gl" #name);
        LBL_GL_FUNCTIONS(LBL_GL_LOAD)
#undef LBL_GL_LOAD
    }
};

/// A GL 4.5 core context, current on the thread that created it.
class Context {
public:
    /// Mesa's off-screen renderer: always software (llvmpipe).
    static Context osmesa() {
        Context c;
        const int attributes[] = {OSMESA_FORMAT,
                                  OSMESA_RGBA,
                                  OSMESA_DEPTH_BITS,
                                  0,
                                  OSMESA_PROFILE,
                                  OSMESA_CORE_PROFILE,
                                  OSMESA_CONTEXT_MAJOR_VERSION,
                                  4,
                                  OSMESA_CONTEXT_MINOR_VERSION,
                                  5,
                                  0};
        c.osmesa_ = OSMesaCreateContextAttribs(attributes, nullptr);
        if (!c.osmesa_) throw Unavailable("OSMesa could not create an OpenGL 4.5 core context");
        c.surface_.resize(4 * 4 * 4);
        if (!OSMesaMakeCurrent(c.osmesa_, c.surface_.data(), GL_UNSIGNED_BYTE, 4, 4))
            throw Unavailable("OSMesa could not make its context current");
        c.finish_loading([](const char* name) { return OSMesaGetProcAddress(name); });
        return c;
    }

    /// EGL's device platform, headless: the first hardware device, else Mesa's software device.
    static Context egl() {
#if LBL_GL_WITH_EGL
        auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
        auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
            eglGetProcAddress("eglQueryDeviceStringEXT"));
        auto platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
            eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!query_devices || !query_string || !platform_display)
            throw Unavailable("EGL has no device platform (EGL_EXT_device_enumeration, EGL_EXT_platform_device)");
        EGLDeviceEXT devices[16];
        EGLint count = 0;
        if (!query_devices(16, devices, &count) || count == 0) throw Unavailable("EGL found no device");
        int chosen = 0;
        for (int d = 0; d < count; ++d) {
            const char* extensions = query_string(devices[d], EGL_EXTENSIONS);
            if (!extensions || std::string(extensions).find("EGL_MESA_device_software") == std::string::npos) {
                chosen = d;
                break;
            }
        }
        Context c;
        c.display_ = platform_display(EGL_PLATFORM_DEVICE_EXT, devices[chosen], nullptr);
        EGLint major = 0, minor = 0;
        if (c.display_ == EGL_NO_DISPLAY || !eglInitialize(c.display_, &major, &minor))
            throw Unavailable("EGL could not initialise device " + std::to_string(chosen) + " of " +
                              std::to_string(count));
        if (!eglBindAPI(EGL_OPENGL_API)) throw Unavailable("EGL has no desktop OpenGL");
        const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        EGLConfig config = nullptr;
        EGLint configs = 0;
        eglChooseConfig(c.display_, config_attributes, &config, 1, &configs);
        const EGLint context_attributes[] = {
            EGL_CONTEXT_MAJOR_VERSION,           4,       EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
        c.egl_ = eglCreateContext(c.display_, configs ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, context_attributes);
        if (c.egl_ == EGL_NO_CONTEXT) throw Unavailable("EGL could not create an OpenGL 4.5 core context");
        if (!eglMakeCurrent(c.display_, EGL_NO_SURFACE, EGL_NO_SURFACE, c.egl_))
            throw Unavailable("EGL could not make a surfaceless context current");
        c.finish_loading([](const char* name) { return eglGetProcAddress(name); });
        return c;
#else
        throw Unavailable("this build has no EGL (libEGL was not found when it was configured)");
#endif
    }

    /// "osmesa" or "egl".
    static Context create(const std::string& platform) {
        if (platform == "osmesa") return osmesa();
        if (platform == "egl") return egl();
        throw std::invalid_argument("GL platform '" + platform + "' is not one of osmesa, egl");
    }

    Context(Context&& other) noexcept { swap(other); }
    Context& operator=(Context&& other) noexcept {
        swap(other);
        return *this;
    }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    ~Context() {
        if (osmesa_) OSMesaDestroyContext(osmesa_);
#if LBL_GL_WITH_EGL
        if (egl_ != EGL_NO_CONTEXT) {
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglDestroyContext(display_, egl_);
        }
        if (display_ != EGL_NO_DISPLAY) eglTerminate(display_);
#endif
    }

    [[nodiscard]] const Functions& gl() const { return gl_; }
    [[nodiscard]] const std::string& version() const { return version_; }
    [[nodiscard]] const std::string& renderer() const { return renderer_; }
    /// GL_MAX_SHADER_STORAGE_BLOCK_SIZE: the largest buffer one shader can address, in bytes.
    [[nodiscard]] long long max_storage_block() const { return max_storage_block_; }

private:
    Context() = default;

    void swap(Context& other) noexcept {
        std::swap(osmesa_, other.osmesa_);
        std::swap(surface_, other.surface_);
#if LBL_GL_WITH_EGL
        std::swap(display_, other.display_);
        std::swap(egl_, other.egl_);
#endif
        std::swap(gl_, other.gl_);
        std::swap(version_, other.version_);
        std::swap(renderer_, other.renderer_);
        std::swap(max_storage_block_, other.max_storage_block_);
    }

    template <class Loader>
    void finish_loading(Loader get) {
        gl_.load(get);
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

    OSMesaContext osmesa_ = nullptr;
    std::vector<unsigned char> surface_;
#if LBL_GL_WITH_EGL
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext egl_ = EGL_NO_CONTEXT;
#endif
    Functions gl_;
    std::string version_, renderer_;
    long long max_storage_block_ = 0;
};

/// A linked program from one or more stages. Compile and link errors throw ShaderError with the
/// driver's log and the line-numbered source of the stage at fault.
class Program {
public:
    struct Stage {
        GLenum type;
        std::string source;
    };

    Program(const Context& context, const std::vector<Stage>& stages) : gl_(&context.gl()) {
        program_ = gl_->CreateProgram();
        std::vector<GLuint> shaders;
        for (const Stage& stage : stages) {
            const GLuint shader = gl_->CreateShader(stage.type);
            const char* text = stage.source.c_str();
            gl_->ShaderSource(shader, 1, &text, nullptr);
            gl_->CompileShader(shader);
            GLint ok = 0;
            gl_->GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
            if (!ok) {
                GLchar log[4096] = {};
                gl_->GetShaderInfoLog(shader, sizeof log, nullptr, log);
                gl_->DeleteShader(shader);
                for (GLuint other : shaders) gl_->DeleteShader(other);
                gl_->DeleteProgram(program_);
                throw glsl::ShaderError("the GL driver did not compile the generated shader:\n" + std::string(log) +
                                        "\n" + glsl::numbered(stage.source));
            }
            gl_->AttachShader(program_, shader);
            shaders.push_back(shader);
        }
        gl_->LinkProgram(program_);
        for (GLuint shader : shaders) gl_->DeleteShader(shader);
        GLint ok = 0;
        gl_->GetProgramiv(program_, GL_LINK_STATUS, &ok);
        if (!ok) {
            GLchar log[4096] = {};
            gl_->GetProgramInfoLog(program_, sizeof log, nullptr, log);
            gl_->DeleteProgram(program_);
            throw glsl::ShaderError("the GL driver did not link the generated shader:\n" + std::string(log) + "\n" +
                                    glsl::numbered(stages.back().source));
        }
    }
    Program(const Program&) = delete;
    Program& operator=(const Program&) = delete;
    ~Program() { gl_->DeleteProgram(program_); }

    void use() const { gl_->UseProgram(program_); }
    void finish() const { gl_->Finish(); }

protected:
    const Functions* gl_;
    GLuint program_ = 0;
};

/// A compute program.
class ComputeProgram : public Program {
public:
    ComputeProgram(const Context& context, const std::string& source)
        : Program(context, {{GL_COMPUTE_SHADER, source}}) {}

    /// Runs groups_x work groups; their writes are visible to the next dispatch and to reads.
    void dispatch(unsigned groups_x) const {
        use();
        gl_->DispatchCompute(groups_x, 1, 1);
        gl_->MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    }
};

/// A shader storage buffer of floats bound to a binding point.
class StorageBuffer {
public:
    StorageBuffer(const Context& context, std::span<const float> data) : gl_(&context.gl()), size_(data.size()) {
        const long long bytes = static_cast<long long>(data.size_bytes());
        if (bytes > context.max_storage_block())
            throw std::invalid_argument("a buffer of " + std::to_string(bytes) + " bytes exceeds the GL limit of " +
                                        std::to_string(context.max_storage_block()) + " bytes per storage buffer (" +
                                        context.renderer() + ")");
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
