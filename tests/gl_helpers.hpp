#pragma once
// What the GL tests share.
#include <catch2/catch.hpp>

#include <dlfcn.h>
#include <link.h>

#include <optional>

#include <lbl/backend/gl/context.hpp>

#include "require.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define LBL_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LBL_TEST_ASAN 1
#endif
#endif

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

/// Under AddressSanitizer: marks every shared library loaded so far never to be unloaded. EGL
/// closes the driver it loaded before LeakSanitizer looks; what the driver still held in its own
/// globals then looks leaked, from a module no suppression (tests/sanitizers/lsan.supp) can name.
inline void keep_loaded_libraries_for_leak_reports() {
#ifdef LBL_TEST_ASAN
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void*) {
            if (info->dlpi_name && info->dlpi_name[0] != '\0')
                dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
            return 0;
        },
        nullptr);
#endif
}

}  // namespace lbl::test
