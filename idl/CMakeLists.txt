# The wire types. fastddsgen turns ddsrl.idl into C++ at build time; the generated files live
# only in the build tree and are never committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
set(_gen_sources
  ${_gen_dir}/ddsrl.cxx
  ${_gen_dir}/ddsrlPubSubTypes.cxx)
set(_gen_headers
  ${_gen_dir}/ddsrl.h
  ${_gen_dir}/ddsrlPubSubTypes.h)

add_custom_command(
  OUTPUT ${_gen_sources} ${_gen_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${_gen_dir} ${CMAKE_CURRENT_SOURCE_DIR}/ddsrl.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ddsrl.idl
  COMMENT "fastddsgen: generating the ddsrl wire types"
  VERBATIM)

add_library(ddsrl_idl STATIC ${_gen_sources} ${_gen_headers})
# Generated code is not ours to warn about.
target_compile_options(ddsrl_idl PRIVATE -w)
target_include_directories(ddsrl_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ddsrl_idl PUBLIC fastrtps fastcdr)
set_target_properties(ddsrl_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
