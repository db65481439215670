find_package(GTest REQUIRED)
include(GoogleTest)

# apsis_add_test(<name> SOURCES ... LIBS ...): one GoogleTest executable registered with CTest.
function(apsis_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  apsis_target_options(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

add_subdirectory(core)
if(APSIS_BUILD_SERVICE)
  add_subdirectory(server)
  add_subdirectory(client)
endif()
