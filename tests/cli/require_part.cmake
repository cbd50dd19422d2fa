# A test for an optional part the build did not find: fails where the test preset requires
# every part (LBL_TESTS_REQUIRE=all), says so otherwise. WHY, where given, says what is missing.
if(NOT DEFINED WHY)
    set(WHY "${PART} was not found when the build was configured")
endif()
if("$ENV{LBL_TESTS_REQUIRE}" STREQUAL "all")
    message(FATAL_ERROR "${WHY}, so its tests are missing (LBL_TESTS_REQUIRE=all: every part is required)")
endif()
message(STATUS "${WHY}: its tests are left out")
