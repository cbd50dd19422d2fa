#pragma once
// A q x q matrix over a descriptor's directions: an update matrix Lambda, a
// phase matrix.
#include <Eigen/Core>

#include "lbl/descriptor/descriptor.hpp"

namespace lbl {

template <Descriptor D>
using Matrix = Eigen::Matrix<double, D::q, D::q>;

}  // namespace lbl
