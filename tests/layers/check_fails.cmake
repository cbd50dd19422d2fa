# cmake -DCHECK=<lblCheckLayers.cmake> -DROOT=<include folder> -DWORK=<scratch folder> -P check_fails.cmake
#
# That the layer check fails where it should: on a copy of the headers given an include of a
# layer above (core including mpi), and on one given a folder in no layer; each failure must
# name the file, the line and the layers.
file(REMOVE_RECURSE "${WORK}")

function(expect_failure case edit_file edit_text pattern)
    set(copy "${WORK}/${case}")
    file(COPY "${ROOT}/lbl" DESTINATION "${copy}")
    file(APPEND "${copy}/lbl/${edit_file}" "${edit_text}")
    execute_process(COMMAND "${CMAKE_COMMAND}" "-DROOT=${copy}" -P "${CHECK}"
        RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE out)
    if(status EQUAL 0)
        message(FATAL_ERROR "${case}: the layer check passed a tree it should refuse:\n${out}")
    endif()
    if(NOT out MATCHES "${pattern}")
        message(FATAL_ERROR "${case}: the layer check failed without naming the include (expected /${pattern}/):\n${out}")
    endif()
    message(STATUS "${case}: refused as expected")
endfunction()

# The last line of core/extents.hpp, appended: its number is the file's lines plus one.
file(READ "${ROOT}/lbl/core/extents.hpp" text)
string(REGEX MATCHALL "\n" newlines "${text}")
list(LENGTH newlines count)
math(EXPR line "${count} + 1")
expect_failure(upward core/extents.hpp "#include \"lbl/mpi/rank_domain.hpp\"\n"
    "lbl/core/extents\\.hpp:${line}: core includes mpi \\(lbl/mpi/rank_domain\\.hpp\\), a layer above it")
expect_failure(angle_brackets phase/isotropic.hpp "  #  include <lbl/collision/collision.hpp>\n"
    "lbl/phase/isotropic\\.hpp:[0-9]+: phase includes collision \\(lbl/collision/collision\\.hpp\\)")
expect_failure(unplaced_folder core/value.hpp "#include \"lbl/nowhere/thing.hpp\"\n"
    "lbl/core/value\\.hpp:[0-9]+: includes lbl/nowhere/thing\\.hpp, whose folder is in no layer")
