# apsis_core: the planner and the fitter. Plain C++20: no gRPC, no protobuf, no I/O.
add_library(apsis_core
  src/equinoctial.cpp
  src/dynamics.cpp
  src/phase_engine.cpp
  src/steering.cpp
  src/transfer.cpp
  src/spencer_culp.cpp
  src/minimum_time.cpp
  src/hybrid_nonlinear_solver.cpp
  src/indirect_minimum_time.cpp
  src/minimum_propellant.cpp
  src/averaged.cpp
  src/bounds.cpp
  src/impulsive.cpp
  src/validate.cpp
  src/fit.cpp
  src/guidance.cpp
  src/guidance_replay.cpp
  src/guidance_set.cpp
  src/guidance_flight.cpp
  src/averaged_dynamics.cpp
  src/averaged_minimum_time.cpp
  src/averaged_transfer.cpp
  src/averaged_spencer_culp.cpp
  src/sun.cpp
  src/time_scales.cpp
  src/frames.cpp
  src/ccsds_oem.cpp
  src/ccsds_ocm.cpp
  src/gmat_script.cpp
)
add_library(apsis::core ALIAS apsis_core)
target_include_directories(apsis_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(NLopt REQUIRED)
target_link_libraries(apsis_core PUBLIC Eigen3::Eigen PRIVATE Boost::boost spdlog::spdlog NLopt::nlopt)
apsis_target_options(apsis_core)
# The averaged Gauss equations' quadrature (every right-hand side of the averaged solver) at -O3
# in optimized builds: the GTO shadow + J2 solve of apsis_averaged_bench takes 26 % less CPU
# than at -O2 (244 → 180 ms, the same 16,955 right-hand sides to the same Δv), where -O3 on the
# rest of core gains nothing measurable (the averaged flights) or changes the indirect solver's
# path (minimum time at 0.1 N/kg: 0.93 → 1.3 s).
set_source_files_properties(src/averaged_dynamics.cpp PROPERTIES
                            COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo>:-O3>")

# apsis/version.hpp (generated into the build tree): project(VERSION) and the git revision at
# configure time.
find_package(Git QUIET)
set(APSIS_GIT_REVISION "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE _apsis_git_revision OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _apsis_git_result ERROR_QUIET)
  if(_apsis_git_result EQUAL 0 AND _apsis_git_revision)
    set(APSIS_GIT_REVISION "${_apsis_git_revision}")
  endif()
endif()
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apsis/version.hpp @ONLY)
# apsis::version: the header alone, for programs that do not link core (the client).
add_library(apsis_version INTERFACE)
add_library(apsis::version ALIAS apsis_version)
target_include_directories(apsis_version INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(apsis_core PUBLIC apsis::version)
