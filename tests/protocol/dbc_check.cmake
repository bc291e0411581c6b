# Runs the DBC check: the codec's vectors piped into dbc-check/check.mjs.
# cmake -DVECTORS=<psocal-dbc-vectors> -DNODE=<node> -DCHECK_DIR=<dbc-check> -DDBC=<psocal.dbc>
#       [-DUNIT=<node id> -DGENERATOR=<dbc/for-node.mjs> -DOUT=<generated.dbc>]
#       -P dbc_check.cmake
# With UNIT, the DBC checked is the one GENERATOR writes for that node, against the vectors
# addressed to it.
foreach(var VECTORS CHECK_DIR DBC)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "dbc_check.cmake: -D${var}=... is required")
  endif()
endforeach()

set(install_hint "npm ci --prefix tests/protocol/dbc-check --no-audit --no-fund (part of `make deps`)")
if("${NODE}" STREQUAL "")
  message(FATAL_ERROR
    "Node.js was not found when configuring: install Debian's nodejs and npm, run "
    "${install_hint} and configure again.")
endif()
if(NOT EXISTS "${CHECK_DIR}/node_modules/candied/package.json")
  message(FATAL_ERROR
    "${CHECK_DIR}/node_modules is missing (candied is not installed): run ${install_hint}.")
endif()

set(unit_args "")
if(DEFINED UNIT)
  execute_process(COMMAND "${NODE}" "${GENERATOR}" "${UNIT}" "${DBC}"
    OUTPUT_FILE "${OUT}" RESULT_VARIABLE generated)
  if(NOT generated EQUAL 0)
    message(FATAL_ERROR "${GENERATOR} ${UNIT} failed: ${generated}")
  endif()
  set(DBC "${OUT}")
  set(unit_args "${UNIT}")
endif()

execute_process(
  COMMAND "${VECTORS}" ${unit_args}
  COMMAND "${NODE}" "${CHECK_DIR}/check.mjs" "${DBC}"
  RESULTS_VARIABLE results)
list(GET results 0 vectors_result)
list(GET results 1 check_result)
if(NOT vectors_result EQUAL 0)
  message(FATAL_ERROR "psocal-dbc-vectors failed: ${vectors_result}")
endif()
if(NOT check_result EQUAL 0)
  message(FATAL_ERROR "the DBC does not decode the codec's frames as expected (see above)")
endif()
