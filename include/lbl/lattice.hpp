#pragma once
// lbl: lattice-Boltzmann light transport. The umbrella header.
#include "lbl/core/density_field.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/core/value.hpp"

#include "lbl/descriptor/d1q2.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/descriptor/d3q27.hpp"
#include "lbl/descriptor/descriptor.hpp"

#include "lbl/layout/aos.hpp"
#include "lbl/layout/aosoa.hpp"
#include "lbl/layout/block_mask.hpp"
#include "lbl/layout/layout.hpp"
#include "lbl/layout/soa.hpp"

#include "lbl/streaming/streaming.hpp"

#include "lbl/populations/population_lattice.hpp"

#include "lbl/phase/henyey_greenstein.hpp"
#include "lbl/phase/isotropic.hpp"

#include "lbl/collision/collision.hpp"
#include "lbl/collision/seed_anisotropic.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/collision/seed_isotropic.hpp"
#include "lbl/collision/two_stream.hpp"
#include "lbl/collision/vacuum.hpp"

#include "lbl/backend/cpu/measure_diffusion.hpp"
#include "lbl/backend/cpu/simd.hpp"
#include "lbl/backend/cpu/stream_collide.hpp"

#include "lbl/analysis/chandrasekhar.hpp"
#include "lbl/analysis/diffusion.hpp"
#include "lbl/analysis/phase_moments.hpp"

#include "lbl/io/mitsuba_vol.hpp"
#include "lbl/scene/cloud_generator.hpp"

// Included on their own, for what they bring: lbl/reference/monte_carlo.hpp (the
// image writer), lbl/io/openvdb.hpp (OpenVDB), lbl/backend/gl/*.hpp (GL).
