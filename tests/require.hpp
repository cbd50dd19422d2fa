#pragma once
// A test that lacks an optional part (GL, the sample data) skips with a warning in a plain ctest
// run, and fails where the test preset asks for every part (LBL_TESTS_REQUIRE=all in
// CMakePresets.json): the README's test command installs them all, so a skip there would hide
// a test that no longer runs.
#include <cstdlib>
#include <string_view>

#include <catch2/catch.hpp>

namespace lbl::test {

inline bool every_part_required() {
    const char* v = std::getenv("LBL_TESTS_REQUIRE");
    return v && std::string_view(v) == "all";
}

}  // namespace lbl::test

/// Skips the running test (a warning), or fails it where every part is required.
#define LBL_SKIP(message)                                                                     \
    do {                                                                                      \
        if (lbl::test::every_part_required()) FAIL(message << " (LBL_TESTS_REQUIRE=all)");    \
        WARN(message);                                                                        \
        return;                                                                               \
    } while (false)
