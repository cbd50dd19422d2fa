#pragma once
// A test that lacks an optional part (GL, the sample data) skips with a warning in a plain ctest
// run, and fails where the test preset asks for every part (LBL_TESTS_REQUIRE=all in
// CMakePresets.json): the README's test command installs them all, so a skip there would hide
// a test that no longer runs.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include <catch2/catch.hpp>

namespace lbl::test {

inline bool every_part_required() {
    const char* v = std::getenv("LBL_TESTS_REQUIRE");
    return v && std::string_view(v) == "all";
}

/// Whether a missing sample file fails: every part required, and the sample folder itself
/// present (a checkout without the folder beside it has no sample data to lose).
inline bool sample_required(const std::string& file) {
    return every_part_required() && std::filesystem::is_directory(std::filesystem::path(file).parent_path());
}

}  // namespace lbl::test

/// Skips the running test for want of the sample file `path` (a warning), or fails it where
/// sample_required(path).
#define LBL_SKIP_SAMPLE(path, message)                                                        \
    do {                                                                                      \
        if (lbl::test::sample_required(std::string(path))) FAIL(message << " (LBL_TESTS_REQUIRE=all)"); \
        WARN(message);                                                                        \
        return;                                                                               \
    } while (false)

/// Skips the running test (a warning), or fails it where every part is required.
#define LBL_SKIP(message)                                                                     \
    do {                                                                                      \
        if (lbl::test::every_part_required()) FAIL(message << " (LBL_TESTS_REQUIRE=all)");    \
        WARN(message);                                                                        \
        return;                                                                               \
    } while (false)
