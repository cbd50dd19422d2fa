# Runs COMMAND; fails unless it exits with STATUS and its output matches REGEX (and, where REJECT
# is given, does not match it).
execute_process(COMMAND ${COMMAND} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT status STREQUAL STATUS)
    message(FATAL_ERROR "exit status ${status}, expected ${STATUS}\nstdout: ${out}\nstderr: ${err}")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
    message(FATAL_ERROR "output does not match '${REGEX}'\nstdout: ${out}\nstderr: ${err}")
endif()
if(DEFINED REJECT AND "${out}${err}" MATCHES "${REJECT}")
    message(FATAL_ERROR "output matches '${REJECT}', which it must not\nstdout: ${out}\nstderr: ${err}")
endif()
message(STATUS "ok: ${out}${err}")
