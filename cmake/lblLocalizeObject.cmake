# cmake -DLINKER=ld -DNM=nm -DOBJCOPY=objcopy -DINPUTS="a.o|b.o" -DKEEP=<regex> -DOUTPUT=out.o
#       [-DAR=ar -DARCHIVE=lib.a] [-DALLOW_STARTUP=ON] -P lblLocalizeObject.cmake
#
# Links the objects of one instruction set into one relocatable object whose only global
# symbols are those whose (mangled) names match KEEP: every inline function and template those
# files compiled for a wider instruction set stays theirs, instead of the linker taking it for
# the same function elsewhere in the program (lbl_isa_library in lblKernels.cmake). With
# ARCHIVE, the archive is then made anew holding that object alone.
foreach(var LINKER NM OBJCOPY INPUTS KEEP OUTPUT)
    if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
        message(FATAL_ERROR "lblLocalizeObject: ${var} is not set")
    endif()
endforeach()
string(REPLACE "|" ";" inputs "${INPUTS}")
list(FILTER inputs EXCLUDE REGEX "\\.(gch|pch)$")  # a precompiled header is among a target's objects
set(partial "${OUTPUT}.partial.o")
# --force-group-allocation: the COMDAT groups become plain sections, so that the final link
# cannot drop these copies for another file's.
execute_process(COMMAND "${LINKER}" -r --force-group-allocation -o "${partial}" ${inputs}
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
    message(FATAL_ERROR "lblLocalizeObject: ${LINKER} -r failed: ${err}")
endif()
# Code that runs before main would run on every CPU: an object built for one instruction set may
# hold none (no namespace-scope object with a constructor).
execute_process(COMMAND "${NM}" --defined-only "${partial}" OUTPUT_VARIABLE all_symbols RESULT_VARIABLE rc)
if(NOT ALLOW_STARTUP AND rc EQUAL 0 AND all_symbols MATCHES "_GLOBAL__sub_I_[A-Za-z0-9_.]*")
    file(REMOVE "${partial}")
    message(FATAL_ERROR "lblLocalizeObject: ${OUTPUT} would run start-up code (${CMAKE_MATCH_0}), built for an "
                        "instruction set the CPU may lack; make its objects with constructors function-local statics")
endif()
execute_process(COMMAND "${NM}" --defined-only --extern-only "${partial}"
                OUTPUT_VARIABLE symbols RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
    message(FATAL_ERROR "lblLocalizeObject: ${NM} failed: ${err}")
endif()
string(REPLACE "\n" ";" lines "${symbols}")
set(keep "")
foreach(line IN LISTS lines)
    if(line MATCHES "^[0-9a-fA-F]* +[A-Za-z] +(.+)$")
        set(name "${CMAKE_MATCH_1}")
        if(name MATCHES "${KEEP}")
            list(APPEND keep "--keep-global-symbol=${name}")
        endif()
    endif()
endforeach()
if(NOT keep)
    message(FATAL_ERROR "lblLocalizeObject: no symbol of ${inputs} matches ${KEEP}")
endif()
execute_process(COMMAND "${OBJCOPY}" ${keep} "${partial}" "${OUTPUT}" RESULT_VARIABLE rc ERROR_VARIABLE err)
file(REMOVE "${partial}")
if(NOT rc EQUAL 0)
    message(FATAL_ERROR "lblLocalizeObject: ${OBJCOPY} failed: ${err}")
endif()
if(DEFINED ARCHIVE AND NOT ARCHIVE STREQUAL "")
    if(NOT DEFINED AR OR AR STREQUAL "")
        message(FATAL_ERROR "lblLocalizeObject: ARCHIVE needs AR")
    endif()
    file(REMOVE "${ARCHIVE}")
    execute_process(COMMAND "${AR}" qcs "${ARCHIVE}" "${OUTPUT}" RESULT_VARIABLE rc ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
        file(REMOVE "${ARCHIVE}")
        message(FATAL_ERROR "lblLocalizeObject: ${AR} failed: ${err}")
    endif()
endif()
