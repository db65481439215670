# apsis_server_lib: the gRPC adapter around apsis::core (handlers, validation, conversion,
# error mapping, server assembly). apsis-server: flags only (main.cpp).

find_package(gRPC CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)

add_library(apsis_server_lib
  src/call.cpp
  src/conversion.cpp
  src/fit.cpp
  src/fit_service.cpp
  src/logging.cpp
  src/metrics.cpp
  src/server.cpp
  src/service.cpp
  src/status.cpp
  src/trade.cpp
  src/trade_service.cpp
  src/trajectory_service.cpp
  src/validation.cpp
)
add_library(apsis::server ALIAS apsis_server_lib)
target_include_directories(apsis_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(apsis_server_lib
  PUBLIC apsis::core apsis::proto gRPC::grpc++ spdlog::spdlog Threads::Threads
         prometheus-cpp::core
  PRIVATE gRPC::grpc++_reflection absl::status prometheus-cpp::pull)
apsis_target_options(apsis_server_lib)

add_executable(apsis-server main.cpp)
target_link_libraries(apsis-server PRIVATE apsis::server CLI11::CLI11)
apsis_target_options(apsis-server)
install(TARGETS apsis-server RUNTIME DESTINATION bin)
