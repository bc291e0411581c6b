# Tests of the CAN protocol: the codec's own unit tests, and the independent check of
# dbc/psocal.dbc (the codec's vectors decoded by candied, a DBC decoder in Node.js).
add_executable(psocal-protocol-tests codec_test.cpp)
target_link_libraries(psocal-protocol-tests PRIVATE psocal::protocol GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-protocol-tests PROPERTIES LABELS "unit")

find_package(nlohmann_json 3 REQUIRED)
add_executable(psocal-dbc-vectors dbc_vectors.cpp)
target_link_libraries(psocal-dbc-vectors PRIVATE
  psocal::protocol nlohmann_json::nlohmann_json psocal_warnings)

# The check needs Node.js and the pinned candied in dbc-check/node_modules (installed by
# `npm ci` in the deps step); without either the test fails and says what to run.
find_program(PSOCAL_NODE_EXECUTABLE NAMES node nodejs)
if(NOT PSOCAL_NODE_EXECUTABLE)
  set(PSOCAL_NODE_EXECUTABLE "")
endif()
add_test(NAME protocol.dbc_check
  COMMAND ${CMAKE_COMMAND}
    -DVECTORS=$<TARGET_FILE:psocal-dbc-vectors>
    -DNODE=${PSOCAL_NODE_EXECUTABLE}
    -DCHECK_DIR=${CMAKE_CURRENT_SOURCE_DIR}/dbc-check
    -DDBC=${PROJECT_SOURCE_DIR}/dbc/psocal.dbc
    -P ${CMAKE_CURRENT_SOURCE_DIR}/dbc_check.cmake)
set_tests_properties(protocol.dbc_check PROPERTIES LABELS "dbc")

# The DBC of other nodes, generated from psocal.dbc by dbc/for-node.mjs, checked the same way
# against the vectors addressed to that node.
foreach(unit 1 7 15)
  add_test(NAME protocol.dbc_check_node${unit}
    COMMAND ${CMAKE_COMMAND}
      -DVECTORS=$<TARGET_FILE:psocal-dbc-vectors>
      -DNODE=${PSOCAL_NODE_EXECUTABLE}
      -DCHECK_DIR=${CMAKE_CURRENT_SOURCE_DIR}/dbc-check
      -DDBC=${PROJECT_SOURCE_DIR}/dbc/psocal.dbc
      -DUNIT=${unit}
      -DGENERATOR=${PROJECT_SOURCE_DIR}/dbc/for-node.mjs
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/psocal_node${unit}.dbc
      -P ${CMAKE_CURRENT_SOURCE_DIR}/dbc_check.cmake)
  set_tests_properties(protocol.dbc_check_node${unit} PROPERTIES LABELS "dbc")
endforeach()
