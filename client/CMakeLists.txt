# The `apsis` command-line client: library apsis_client_lib (request building, channel/target
# handling, calls, output formats, error reports) and the one-file main.cpp. Also the Python
# example's stubs, generated at build time (never committed).

find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(apsis_client_lib
  src/channel.cpp
  src/client.cpp
  src/fit.cpp
  src/format.cpp
  src/paper.cpp
  src/plan_plot.cpp
  src/progress.cpp
  src/request.cpp
  src/status_report.cpp
  src/svg.cpp
  src/trade.cpp
)
add_library(apsis::client ALIAS apsis_client_lib)
target_include_directories(apsis_client_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(apsis_client_lib PUBLIC apsis::proto gRPC::grpc++ PRIVATE fmt::fmt)
apsis_target_options(apsis_client_lib)

add_executable(apsis main.cpp)
target_link_libraries(apsis PRIVATE apsis::client apsis::version CLI11::CLI11)
apsis_target_options(apsis)

# Python stubs for client/examples/plan_and_sweep.py: apsis/v1/*_pb2*.py and google/rpc/*_pb2.py
# (for the error details) in ${APSIS_PYTHON_STUBS_DIR}, from Debian's protoc and
# grpc_python_plugin. The google/rpc protos are the ones proto/ extracts for its own build.
find_program(APSIS_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(APSIS_PYTHON_STUBS_DIR "${CMAKE_CURRENT_BINARY_DIR}/python" CACHE INTERNAL
    "Generated Python stubs of apsis.v1")
set(_py "${APSIS_PYTHON_STUBS_DIR}")
set(_py_outputs
  "${_py}/apsis/v1/transfer_planner_pb2.py"
  "${_py}/apsis/v1/transfer_planner_pb2_grpc.py"
  "${_py}/google/rpc/status_pb2.py"
  "${_py}/google/rpc/error_details_pb2.py")
set(_py_import_args "")
foreach(_dir IN LISTS APSIS_PROTO_IMPORT_DIRS)
  list(APPEND _py_import_args -I "${_dir}")
endforeach()
add_custom_command(
  OUTPUT ${_py_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_py}"
  COMMAND protobuf::protoc ${_py_import_args} --python_out "${_py}" --grpc_python_out "${_py}"
          "--plugin=protoc-gen-grpc_python=${APSIS_GRPC_PYTHON_PLUGIN}"
          "${APSIS_PROTO_DIR}/apsis/v1/transfer_planner.proto"
  COMMAND protobuf::protoc ${_py_import_args} --python_out "${_py}"
          google/rpc/status.proto google/rpc/error_details.proto
  DEPENDS "${APSIS_PROTO_DIR}/apsis/v1/transfer_planner.proto" apsis_proto
  COMMENT "Generating the Python stubs of apsis.v1 for client/examples"
  VERBATIM)
add_custom_target(apsis_python_stubs ALL DEPENDS ${_py_outputs})
