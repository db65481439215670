# Client tests: unit tests of request building, targets, error reports and output formats;
# end-to-end tests of the real `apsis` and `apsis-server` binaries (and the Python example).
# Test names start with "client." and carry the label "client": `ctest -L client`.

function(_apsis_client_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  apsis_target_options(${name})
  gtest_discover_tests(${name} TEST_PREFIX "client." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300 LABELS client)
endfunction()

_apsis_client_test(apsis_client_unit_test
  SOURCES format_test.cpp channel_test.cpp status_report_test.cpp request_test.cpp
  LIBS apsis::client)

_apsis_client_test(apsis_client_fit_unit_test SOURCES fit_svg_test.cpp LIBS apsis::client)
_apsis_client_test(apsis_client_plan_svg_test SOURCES plan_svg_test.cpp LIBS apsis::client)

_apsis_client_test(apsis_client_trade_unit_test SOURCES trade_test.cpp LIBS apsis::client)

_apsis_client_test(apsis_client_e2e_test
  SOURCES e2e_test.cpp process.cpp
  LIBS apsis::proto)
target_compile_definitions(apsis_client_e2e_test PRIVATE
  APSIS_CLIENT_BINARY="$<TARGET_FILE:apsis>"
  APSIS_SERVER_BINARY="$<TARGET_FILE:apsis-server>"
  APSIS_PYTHON_EXAMPLE="${PROJECT_SOURCE_DIR}/client/examples/plan_and_sweep.py"
  APSIS_PYTHON_STUBS_DIR="${APSIS_PYTHON_STUBS_DIR}")
add_dependencies(apsis_client_e2e_test apsis apsis-server apsis_python_stubs)

_apsis_client_test(apsis_client_fit_e2e_test
  SOURCES fit_e2e_test.cpp process.cpp
  LIBS apsis::proto)
find_program(APSIS_PYTHON3 python3 REQUIRED)
target_compile_definitions(apsis_client_fit_e2e_test PRIVATE
  APSIS_CLIENT_BINARY="$<TARGET_FILE:apsis>"
  APSIS_SERVER_BINARY="$<TARGET_FILE:apsis-server>"
  APSIS_PYTHON3="${APSIS_PYTHON3}")
add_dependencies(apsis_client_fit_e2e_test apsis apsis-server)
_apsis_client_test(apsis_client_channel_tls_test SOURCES channel_tls_test.cpp LIBS apsis::client apsis::server)
target_include_directories(apsis_client_channel_tls_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

_apsis_client_test(apsis_client_export_unit_test SOURCES export_request_test.cpp
                   LIBS apsis::client)
_apsis_client_test(apsis_client_export_e2e_test SOURCES export_e2e_test.cpp process.cpp LIBS)
target_compile_definitions(apsis_client_export_e2e_test PRIVATE
  APSIS_CLIENT_BINARY="$<TARGET_FILE:apsis>"
  APSIS_SERVER_BINARY="$<TARGET_FILE:apsis-server>"
  APSIS_EXPECTED_VERSION="${PROJECT_VERSION}")
add_dependencies(apsis_client_export_e2e_test apsis apsis-server)
