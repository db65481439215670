# apsis_proto (alias apsis::proto): C++ code generated from the public API (apsis/v1) plus the
# protos it needs at run time: google.rpc.Status / BadRequest (for error details) and
# grpc.health.v1 (so server reflection can describe the health service).
#
# google/rpc/*.proto come from Debian's libgoogle-common-protos-java jar and are extracted into
# the build tree at build time; health.proto comes from Debian's grpc-proto package.
# Generated code does not get apsis_target_options (it is not warning-clean).

find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

set(APSIS_GOOGLE_COMMON_PROTOS_JAR "/usr/share/java/proto-google-common-protos.jar"
    CACHE FILEPATH "Jar of Debian's libgoogle-common-protos-java (holds google/rpc/*.proto)")
set(APSIS_GRPC_PROTO_DIR "/usr/share/grpc-proto"
    CACHE PATH "Directory of Debian's grpc-proto package (holds grpc/health/v1/health.proto)")
if(NOT EXISTS "${APSIS_GOOGLE_COMMON_PROTOS_JAR}")
  message(FATAL_ERROR "${APSIS_GOOGLE_COMMON_PROTOS_JAR} not found: apt-get install libgoogle-common-protos-java")
endif()
if(NOT EXISTS "${APSIS_GRPC_PROTO_DIR}/grpc/health/v1/health.proto")
  message(FATAL_ERROR "health.proto not found in ${APSIS_GRPC_PROTO_DIR}: apt-get install grpc-proto")
endif()

set(_src_dir "${CMAKE_CURRENT_SOURCE_DIR}")
set(_google_dir "${CMAKE_CURRENT_BINARY_DIR}/google-common-protos")
set(_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${_google_dir}" "${_gen_dir}")

# Import paths for anyone else generating code from our protos (e.g. the Python example).
set(APSIS_PROTO_DIR "${_src_dir}" PARENT_SCOPE)
set(APSIS_PROTO_IMPORT_DIRS "${_src_dir};${_google_dir};${APSIS_GRPC_PROTO_DIR}" PARENT_SCOPE)

set(_google_protos google/rpc/status.proto google/rpc/error_details.proto)
set(_google_proto_files "")
foreach(_p IN LISTS _google_protos)
  list(APPEND _google_proto_files "${_google_dir}/${_p}")
endforeach()
add_custom_command(
  OUTPUT ${_google_proto_files}
  COMMAND ${CMAKE_COMMAND} -E tar xf "${APSIS_GOOGLE_COMMON_PROTOS_JAR}" -- ${_google_protos}
  COMMAND ${CMAKE_COMMAND} -E touch ${_google_proto_files}
  WORKING_DIRECTORY "${_google_dir}"
  DEPENDS "${APSIS_GOOGLE_COMMON_PROTOS_JAR}"
  COMMENT "Extracting google/rpc protos from ${APSIS_GOOGLE_COMMON_PROTOS_JAR}"
  VERBATIM)

set(_import_args -I "${_src_dir}" -I "${_google_dir}" -I "${APSIS_GRPC_PROTO_DIR}"
                 -I "${Protobuf_INCLUDE_DIR}")
set(_generated "")

# apsis_generate(<proto file> <relative name> WITH_GRPC?)
function(_apsis_generate proto_file rel with_grpc)
  string(REGEX REPLACE "\\.proto$" "" _base "${rel}")
  set(_out "${_gen_dir}/${_base}.pb.cc" "${_gen_dir}/${_base}.pb.h")
  set(_args --cpp_out "${_gen_dir}")
  set(_deps "${proto_file}" protobuf::protoc)
  if(with_grpc)
    list(APPEND _out "${_gen_dir}/${_base}.grpc.pb.cc" "${_gen_dir}/${_base}.grpc.pb.h")
    list(APPEND _args --grpc_out "${_gen_dir}"
                      "--plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>")
    list(APPEND _deps gRPC::grpc_cpp_plugin)
  endif()
  add_custom_command(
    OUTPUT ${_out}
    COMMAND protobuf::protoc ${_import_args} ${_args} "${proto_file}"
    DEPENDS ${_deps} ${ARGN}
    COMMENT "Generating C++ from ${rel}"
    VERBATIM)
  set(_generated ${_generated} ${_out} PARENT_SCOPE)
endfunction()

_apsis_generate("${_src_dir}/apsis/v1/transfer_planner.proto" apsis/v1/transfer_planner.proto TRUE)
_apsis_generate("${_google_dir}/google/rpc/status.proto" google/rpc/status.proto FALSE)
_apsis_generate("${_google_dir}/google/rpc/error_details.proto" google/rpc/error_details.proto FALSE)
_apsis_generate("${APSIS_GRPC_PROTO_DIR}/grpc/health/v1/health.proto" grpc/health/v1/health.proto TRUE)

add_library(apsis_proto STATIC ${_generated})
add_library(apsis::proto ALIAS apsis_proto)
# SYSTEM: generated headers are not warning-clean under our -Werror flags.
target_include_directories(apsis_proto SYSTEM PUBLIC "${_gen_dir}")
target_link_libraries(apsis_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(apsis_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
