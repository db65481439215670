# libFuzzer targets (APSIS_FUZZ=ON, clang only): scripts/fuzz.sh builds and runs them.
add_executable(apsis_plan_request_fuzzer plan_request_fuzzer.cpp)
target_link_libraries(apsis_plan_request_fuzzer PRIVATE apsis::server)
target_link_options(apsis_plan_request_fuzzer PRIVATE -fsanitize=fuzzer)
apsis_target_options(apsis_plan_request_fuzzer)
