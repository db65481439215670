find_package(benchmark REQUIRED)

function(apsis_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark benchmark::benchmark_main)
  apsis_target_options(${name})
endfunction()

apsis_add_bench(apsis_planner_bench SOURCES planner_bench.cpp LIBS apsis::core)
apsis_add_bench(apsis_fit_bench SOURCES fit_bench.cpp LIBS apsis::core)
