#pragma once
// The lattice step on the GL backend: the generated compute shader, two
// storage buffers swapped each step (the seed's ping-pong), the inflow (if a
// face is open) and the density (if any) as buffers. The buffers are in layout
// L, unpadded (AoS, SoA or AoSoA); populations move to and from a CPU Lattice
// of any layout.
#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "lbl/backend/gl/context.hpp"
#include "lbl/backend/gl/stream_collide_shader.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/populations/population_lattice.hpp"

namespace lbl::gl {

/// The step's program and buffers for a shader made by glsl::stream_collide_shader; Solver below
/// makes the shader from a collision.
template <Layout L, Descriptor D>
class ShaderSolver {
public:
    static constexpr int q = D::q;

    /// `density` and a source's per-site `source_strength`, if given, are copied to the GPU; the
    /// lattice supplies extents, boundaries and inflow.
    template <class Lat>
    ShaderSolver(const Context& context, const std::string& shader, const Lat& lattice,
                 const DensityField<float>* density = nullptr, const std::vector<float>* source_strength = nullptr)
        : context_(&context),
          extents_(lattice.extents()),
          program_(context, shader),
          current_(context, std::vector<float>(L::template flat_size<q>(extents_.sites()))),
          next_(context, std::vector<float>(L::template flat_size<q>(extents_.sites()))) {
        if (glsl::has_open_face(lattice.boundaries()))
            inflow_.emplace(context, std::vector<float>(lattice.inflow().begin(), lattice.inflow().end()));
        if (density) density_.emplace(context, density->values());
        if (source_strength) source_.emplace(context, *source_strength);
        upload(lattice);
    }

    template <class Lat>
    void upload(const Lat& lattice) {
        std::vector<float> flat(L::template flat_size<q>(extents_.sites()));
        for (std::size_t s = 0; s < extents_.sites(); ++s)
            for (int i = 0; i < q; ++i) flat[buffer_index(s, i)] = float(lattice(s, i));
        current().write(flat);
    }

    template <class Lat>
    void download(Lat& lattice) const {
        const std::vector<float> flat = current().read();
        for (std::size_t s = 0; s < extents_.sites(); ++s)
            for (int i = 0; i < q; ++i) lattice(s, i) = static_cast<typename Lat::value_type>(flat[buffer_index(s, i)]);
    }

    /// Runs `steps` steps; returns the seconds the GPU took (to the end of the last one).
    double step(int steps = 1) {
        const auto start = std::chrono::steady_clock::now();
        const unsigned groups = static_cast<unsigned>((extents_.sites() + glsl::group_size - 1) / glsl::group_size);
        if (inflow_) inflow_->bind(2);
        if (density_) density_->bind(3);
        if (source_) source_->bind(4);
        for (int t = 0; t < steps; ++t) {
            current().bind(0);
            next().bind(1);
            program_.dispatch(groups);
            flip_ = !flip_;
        }
        program_.finish();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

private:
    // The index the shader's population() computes: the same template, instantiated in C++.
    [[nodiscard]] std::size_t buffer_index(std::size_t site, int i) const {
        return L::template population<q>(site, static_cast<std::size_t>(i), extents_.sites());
    }
    const StorageBuffer& current() const { return flip_ ? next_ : current_; }
    const StorageBuffer& next() const { return flip_ ? current_ : next_; }

    const Context* context_;
    Extents extents_;
    ComputeProgram program_;
    StorageBuffer current_, next_;
    std::optional<StorageBuffer> inflow_, density_, source_;
    bool flip_ = false;
};

/// The step of a collision: its generated shader on a ShaderSolver.
template <Layout L, Collision C>
class Solver : public ShaderSolver<L, typename C::descriptor> {
public:
    using D = typename C::descriptor;

    template <class Lat>
    Solver(const Context& context, const C& collision, const Lat& lattice, const DensityField<float>* density = nullptr)
        : ShaderSolver<L, D>(
              context,
              glsl::stream_collide_shader<L>(collision, lattice.extents(), lattice.boundaries(), density != nullptr),
              lattice, density) {}
};

}  // namespace lbl::gl
