#pragma once
// What the GL tests share.
#include <catch2/catch.hpp>

#include <optional>

#include <lbl/backend/gl/context.hpp>

namespace lbl::test {

/// An OSMesa context, or none (and a warning) where GL is unavailable.
inline std::optional<gl::Context> osmesa_or_skip() {
    try {
        return gl::Context::osmesa();
    } catch (const gl::Unavailable& e) {
        WARN("GL tests skipped: " << e.what());
        return std::nullopt;
    }
}

}  // namespace lbl::test
