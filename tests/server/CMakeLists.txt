# Service tests: in-process servers on port 0 (no fixed ports, no sleeps as synchronisation).
find_package(gRPC CONFIG REQUIRED)
add_library(apsis_server_test_support STATIC test_support.cpp)
target_link_libraries(apsis_server_test_support PUBLIC apsis::server)
apsis_target_options(apsis_server_test_support)

apsis_add_test(apsis_server_validation_test SOURCES validation_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_service_test SOURCES service_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_reflection_test SOURCES reflection_test.cpp
               LIBS apsis_server_test_support gRPC::grpc++_reflection GTest::gmock)
apsis_add_test(apsis_server_core_test SOURCES core_service_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_logging_test SOURCES logging_test.cpp LIBS apsis::server)
apsis_add_test(apsis_server_fit_test SOURCES fit_service_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_strategy_test SOURCES strategy_service_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_tls_test SOURCES tls_test.cpp LIBS apsis_server_test_support)
target_include_directories(apsis_server_tls_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
apsis_add_test(apsis_server_observability_test SOURCES observability_test.cpp
               LIBS apsis_server_test_support apsis::client)
apsis_add_test(apsis_server_trajectory_test SOURCES trajectory_service_test.cpp
               LIBS apsis_server_test_support)
apsis_add_test(apsis_server_field_catalogue_test SOURCES field_catalogue_test.cpp
               LIBS apsis::server)
