# Installs the built project into a fresh prefix, then configures and builds a
# consumer that uses only find_package(lbl CONFIG REQUIRED [COMPONENTS gl
# openvdb]) (WITH_GL, WITH_OPENVDB), and runs its lbl::lbl program; the
# consumer.gl and consumer.openvdb tests run the others. A component asked for
# and missing must fail the configuration with a reason. GENERATOR: the build's own.
file(REMOVE_RECURSE ${WORK_DIR})
function(step)
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE out)
    if(NOT status EQUAL 0)
        message(FATAL_ERROR "'${ARGN}' failed (${status}):\n${out}")
    endif()
    set(last_output "${out}" PARENT_SCOPE)
endfunction()
step(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix --component development)
step(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
     -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DWITH_GL=${WITH_GL} -DWITH_OPENVDB=${WITH_OPENVDB})
step(${CMAKE_COMMAND} --build ${WORK_DIR}/build --parallel 2)
step(${WORK_DIR}/build/lbl-consumer)
if(NOT last_output MATCHES "consumer ok")
    message(FATAL_ERROR "consumer printed: ${last_output}")
endif()
message(STATUS "${last_output}")
step(${WORK_DIR}/build/lbl-consumer-scene)
if(NOT last_output MATCHES "consumer scene ok")
    message(FATAL_ERROR "consumer scene printed: ${last_output}")
endif()
message(STATUS "${last_output}")

# Without pkg-config, lbl::gl's OSMesa cannot be found (where the build had no
# GL, the installation lacks lbl::gl): asked for, the component is refused.
if(WITH_GL)
    set(reason "component gl: pkg-config, which finds OSMesa, was not found")
else()
    set(reason "component gl: this installation of lbl was built without it")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/refused -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DWITH_GL=ON -DCMAKE_DISABLE_FIND_PACKAGE_PkgConfig=ON
    RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(status EQUAL 0 OR NOT out MATCHES "${reason}")
    message(FATAL_ERROR "asked for component gl without pkg-config: status ${status}, expected '${reason}'\n${out}")
endif()
message(STATUS "refused as expected: ${reason}")
