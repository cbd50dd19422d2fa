#pragma once
// The generated cloud over ranks: each rank runs the automaton on its block alone,
// its neighbours' activations copied into a halo of two sites after every step
// (the rules' reach), the time average into the box filter's halo, and the
// density into the two sites around the block that the sun's march and the
// renderer read. The random numbers are counter-based, so every rank draws what
// one rank would at its sites: the blocks are one rank's cloud bit for bit, and
// no rank holds the whole lattice.
#include <mpi.h>

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "lbl/mpi/distributed_lattice.hpp"
#include "lbl/scene/cloud_generator.hpp"

namespace lbl::mpi {

/// The cloud's density over this rank's block grown by `width` (Block::grown); the parameters'
/// extents are the grid's lattice.
inline std::vector<float> generate_cloud(const CartesianGrid& grid, const scene::CloudParameters& p,
                                         long long width = 2) {
    const Block& b = grid.block();
    if (p.extents.nx != b.global.nx || p.extents.ny != b.global.ny || p.extents.nz != b.global.nz)
        throw std::invalid_argument("a cloud of other extents than the ranks' lattice");
    FaceBuffers<std::uint8_t> bytes;
    FaceBuffers<float> floats;
    scene::CloudExchange exchange;
    exchange.bytes = [&](long long w, std::span<std::uint8_t> v) { exchange_halo(grid, v, 1, bytes, w); };
    exchange.floats = [&](long long w, std::span<float> v) { exchange_halo(grid, v, 1, floats, w); };
    exchange.largest = [&](float v) { return largest_over_ranks(grid.comm(), v); };
    return scene::generate_cloud_part(p, b.owned_region(), width, exchange);
}

}  // namespace lbl::mpi
