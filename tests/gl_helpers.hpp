#pragma once
// What the GL tests share.
#include <catch2/catch.hpp>

#include <optional>

#include <lbl/backend/gl/context.hpp>

#include "require.hpp"

namespace lbl::test {

/// An OSMesa context, or none (and a warning) where GL is unavailable; where every part is
/// required (require.hpp) the test fails instead.
inline std::optional<gl::Context> osmesa_or_skip() {
    try {
        return gl::Context::osmesa();
    } catch (const gl::Unavailable& e) {
        if (every_part_required()) FAIL("no GL context (LBL_TESTS_REQUIRE=all): " << e.what());
        WARN("GL tests skipped: " << e.what());
        return std::nullopt;
    }
}

}  // namespace lbl::test
