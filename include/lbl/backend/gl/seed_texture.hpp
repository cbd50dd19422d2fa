#pragma once
// The seed's own GPU mapping, generated: a fragment-shader ping-pong over two
// RGBA32F textures of N^2/4 x N q texels, site (i, j, k) and direction m at
// texel ((k % (N/4)) N + i, j q + m), channel k / (N/4). It exists to reproduce
// and measure that design beside the compute path.
//
// Its stored state is the seed's: values that have streamed and not yet
// collided (photon_m(r, t+1) = [C photon(r - c_m, t)]_m). A Lattice holds
// post-collision values, so upload() streams them once on the CPU
// (collision::Vacuum) and download() gives the streamed state of the lattice's
// step count; see tests/test_gl.cpp.
#include <chrono>
#include <sstream>
#include <string>
#include <vector>

#include "lbl/backend/cpu/stream_collide.hpp"
#include "lbl/backend/gl/context.hpp"
#include "lbl/backend/gl/index_functions.hpp"
#include "lbl/backend/gl/stream_collide_shader.hpp"
#include "lbl/codegen/expression.hpp"
#include "lbl/collision/vacuum.hpp"
#include "lbl/core/density_field.hpp"

namespace lbl::glsl {

template <Collision C>
std::string seed_texture_shader(const C& collision, long long n, const Boundaries& b, bool with_density) {
    using D = typename C::descriptor;
    std::string s(templates::seed_texture);
    substitute(s, "Q", std::to_string(D::q));
    substitute(s, "N", std::to_string(n));
    substitute(s, "VELOCITIES", velocities_literal<D>());
    const Extents cube{n, n, n};
    substitute(s, "INDEX_FUNCTIONS", site_number_function(cube) + pull_function(cube, b));
    substitute(s, "DENSITY_AT_SOURCE", with_density ? "density[site_number(s)]" : "1.0");
    substitute(s, "COLLIDE", glsl_function(codegen::record(collision)));
    return s;
}

}  // namespace lbl::glsl

namespace lbl::gl {

template <Collision C>
class SeedTextureSolver {
public:
    using D = typename C::descriptor;
    static constexpr int q = D::q;

    template <class Lat>
    SeedTextureSolver(const Context& context, const C& collision, const Lat& lattice,
                      const DensityField<float>& density)
        : gl_(&context.gl()),
          n_(cube_edge(lattice.extents())),
          width_(static_cast<int>(n_ * n_ / 4)),
          height_(static_cast<int>(n_ * q)),
          program_(context,
                   {{GL_VERTEX_SHADER, std::string(glsl::templates::fullscreen)},
                    {GL_FRAGMENT_SHADER, glsl::seed_texture_shader(collision, n_, lattice.boundaries(), true)}}),
          inflow_(context, std::vector<float>(lattice.inflow().begin(), lattice.inflow().end())),
          density_(context, density.values()) {
        GLint max_size = 0;
        gl_->GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
        if (width_ > max_size || height_ > max_size)
            throw std::invalid_argument("the seed's packing needs a " + std::to_string(width_) + " x " +
                                        std::to_string(height_) + " texture; " + context.renderer() +
                                        " allows at most " + std::to_string(max_size));
        for (int t = 0; t < 2; ++t) {
            gl_->GenTextures(1, &texture_[t]);
            gl_->BindTexture(GL_TEXTURE_2D, texture_[t]);
            gl_->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width_, height_, 0, GL_RGBA, GL_FLOAT, nullptr);
            gl_->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            gl_->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            gl_->GenFramebuffers(1, &framebuffer_[t]);
            gl_->BindFramebuffer(GL_FRAMEBUFFER, framebuffer_[t]);
            gl_->FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_[t], 0);
            if (gl_->CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                throw Unavailable("the GL implementation cannot render to an RGBA32F texture");
        }
        gl_->GenVertexArrays(1, &vertex_array_);
        upload(lattice);
    }
    SeedTextureSolver(const SeedTextureSolver&) = delete;
    SeedTextureSolver& operator=(const SeedTextureSolver&) = delete;
    ~SeedTextureSolver() {
        gl_->DeleteVertexArrays(1, &vertex_array_);
        gl_->DeleteFramebuffers(2, framebuffer_);
        gl_->DeleteTextures(2, texture_);
    }

    /// Writes the lattice's populations, streamed once (the seed's stored state), into the texture.
    template <class Lat>
    void upload(const Lat& lattice) {
        Lat streamed = lattice;
        cpu::stream_collide(streamed, collision::Vacuum<D>{});
        std::vector<float> texels(static_cast<std::size_t>(width_) * height_ * 4);
        for_each_population(
            [&](std::size_t site, int m, std::size_t texel) { texels[texel] = float(streamed(site, m)); });
        gl_->BindTexture(GL_TEXTURE_2D, texture_[current_]);
        gl_->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width_, height_, 0, GL_RGBA, GL_FLOAT, texels.data());
    }

    /// The stored (streamed, not yet collided) populations, into a lattice of the same extents.
    template <class Lat>
    void download(Lat& lattice) const {
        std::vector<float> texels(static_cast<std::size_t>(width_) * height_ * 4);
        gl_->BindTexture(GL_TEXTURE_2D, texture_[current_]);
        gl_->GetTexImage(GL_TEXTURE_2D, 0, GL_RGBA, GL_FLOAT, texels.data());
        for_each_population([&](std::size_t site, int m, std::size_t texel) {
            lattice(site, m) = static_cast<typename Lat::value_type>(texels[texel]);
        });
    }

    /// Runs `steps` draws, swapping the textures (ping-pong); returns the seconds to glFinish.
    double step(int steps = 1) {
        const auto start = std::chrono::steady_clock::now();
        program_.use();
        inflow_.bind(2);
        density_.bind(3);
        gl_->BindVertexArray(vertex_array_);
        gl_->Viewport(0, 0, width_, height_);
        gl_->ActiveTexture(GL_TEXTURE0);
        for (int t = 0; t < steps; ++t) {
            gl_->BindFramebuffer(GL_FRAMEBUFFER, framebuffer_[1 - current_]);
            gl_->BindTexture(GL_TEXTURE_2D, texture_[current_]);
            gl_->DrawArrays(GL_TRIANGLES, 0, 3);
            current_ = 1 - current_;
        }
        program_.finish();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

private:
    static long long cube_edge(const Extents& e) {
        if (e.nx != e.ny || e.ny != e.nz || e.nx % 4 != 0)
            throw std::invalid_argument(
                "the seed's texture packing needs an N x N x N lattice with N divisible by 4, not " +
                std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz));
        return e.nx;
    }

    template <class F>
    void for_each_population(F f) const {
        const long long k_per_channel = n_ / 4;
        for (long long k = 0; k < n_; ++k)
            for (long long j = 0; j < n_; ++j)
                for (long long i = 0; i < n_; ++i)
                    for (int m = 0; m < q; ++m) {
                        const long long u = (k % k_per_channel) * n_ + i, v = j * q + m, c = k / k_per_channel;
                        f(static_cast<std::size_t>((k * n_ + j) * n_ + i), m,
                          static_cast<std::size_t>((v * width_ + u) * 4 + c));
                    }
    }

    const Functions* gl_;
    long long n_;
    int width_, height_;
    Program program_;
    StorageBuffer inflow_, density_;
    GLuint texture_[2] = {0, 0}, framebuffer_[2] = {0, 0}, vertex_array_ = 0;
    int current_ = 0;
};

}  // namespace lbl::gl
