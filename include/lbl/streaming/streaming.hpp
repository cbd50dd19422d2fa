#pragma once
// Streaming patterns: how a step moves populations between memory and sites.
//
// two_buffer   pull from the current buffer into the next, then swap: 2 q
//              concurrent streams (q read, q written) and two buffers.
// in_place     the AA pattern: one buffer, steps alternate between a local
//              step (read site r, collide, write the swapped slots of r) and a
//              neighbour step (read the swapped slots of r - c_i, collide,
//              write slot i of r + c_i). Each location is read and written by
//              the same site, so it is race-free in place: q streams, half the
//              memory. After an even number of steps slot opp(i) of r holds
//              the post-collision f_i(r), the same values as two_buffer,
//              bit for bit; after an odd number t slot i of r holds what has
//              streamed into r and not yet collided, so site densities are
//              those of step t + 1 of two_buffer.
#include <type_traits>

namespace lbl::streaming {

struct two_buffer {
    static constexpr const char* name = "two-buffer";
};
struct in_place {
    static constexpr const char* name = "in-place (AA)";
};

template <class S>
concept Pattern = std::is_same_v<S, two_buffer> || std::is_same_v<S, in_place>;

}  // namespace lbl::streaming
