#pragma once
// The lattice a CPU scene kernel steps (backend/cpu/scene_backend.hpp): SoA,
// in place (one buffer), float populations or the physical model's half.
// Named here, below the backend, so that the memory estimate (memory.hpp)
// sizes what the backend allocates.
#include "lbl/layout/soa.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/streaming/streaming.hpp"

namespace lbl::scene {

template <Descriptor D, PopulationType T = float>
using CpuLattice = Lattice<D, layout::SoA, T, streaming::in_place>;

}  // namespace lbl::scene
