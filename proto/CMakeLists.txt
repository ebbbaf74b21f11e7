# Protobuf schemas. protoc runs at build time; generated code stays in the build tree.
# Imports are written from the repository root ("proto/agent_link.proto").
set(omni_proto_files agent_link.proto match_log.proto match_config.proto ssl/ssl_vision.proto ssl/ssl_referee.proto ssl/ssl_gc_common.proto ssl/ssl_simulation_robot.proto ssl/ssl_simulation_control.proto ssl/ssl_simulation_synchronous.proto ssl/grsim.proto)
set(omni_proto_sources)
set(omni_proto_headers)
foreach(file ${omni_proto_files})
  get_filename_component(dir ${file} DIRECTORY)
  get_filename_component(stem ${file} NAME_WE)
  set(out_dir ${PROJECT_BINARY_DIR}/generated/proto)
  if(dir)
    set(out_dir ${out_dir}/${dir})
  endif()
  list(APPEND omni_proto_sources ${out_dir}/${stem}.pb.cc)
  list(APPEND omni_proto_headers ${out_dir}/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${out_dir}/${stem}.pb.cc ${out_dir}/${stem}.pb.h
    COMMAND protobuf::protoc --cpp_out=${PROJECT_BINARY_DIR}/generated -I ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file} protobuf::protoc
    COMMENT "protoc ${file}"
    VERBATIM)
endforeach()
# Each generated file defines the same file-local tables: never merged into a unity batch.
set_source_files_properties(${omni_proto_sources} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# agent_link_checks: what a received message may hold, checked once per message type.
add_library(omni_proto ${omni_proto_sources} ${omni_proto_headers} agent_link_checks.cc link_decode.cc protobuf_log.cc link_auth.cc)
add_library(omni::proto ALIAS omni_proto)
# Generated headers are included as "proto/agent_link.pb.h" (build/<preset>/generated).
omni_include_root(omni_proto proto)
target_include_directories(omni_proto PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(omni_proto PUBLIC omni::core ${omni_protobuf_link} PRIVATE ${omni_sodium_link} omni::codegen)
