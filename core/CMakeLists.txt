# apsis_core: the planner and the fitter. Plain C++20: no gRPC, no protobuf, no I/O.
add_library(apsis_core
  src/equinoctial.cpp
  src/dynamics.cpp
  src/propagator.cpp
  src/steering.cpp
  src/transfer.cpp
  src/impulsive.cpp
  src/validate.cpp
  src/fit.cpp
  src/guidance.cpp
  src/guidance_replay.cpp
)
add_library(apsis::core ALIAS apsis_core)
target_include_directories(apsis_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(apsis_core PUBLIC Eigen3::Eigen PRIVATE Boost::boost spdlog::spdlog)
apsis_target_options(apsis_core)
