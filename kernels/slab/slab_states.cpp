// The slab's steady states for the collisions lbl::scene::slab_run solves with, compiled once
// for everything that links lbl_slab (the slab tools and tests).
#include <lbl/problems/slab.hpp>

namespace lbl::scene {
LBL_SLAB_STATES()
}  // namespace lbl::scene
