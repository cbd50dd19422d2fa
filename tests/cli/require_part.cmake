# A test for an optional part the build did not find: fails where the test preset requires
# every part (LBL_TESTS_REQUIRE=all), says so otherwise.
if("$ENV{LBL_TESTS_REQUIRE}" STREQUAL "all")
    message(FATAL_ERROR "${PART} was not found when the build was configured, so its tests are missing "
                        "(LBL_TESTS_REQUIRE=all: every part is required)")
endif()
message(STATUS "${PART} not found: its tests are left out")
