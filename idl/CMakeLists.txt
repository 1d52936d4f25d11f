# armtwin_idl: C++ generated from idl/*.idl by fastddsgen at build time, into
# the build tree; regenerated when an .idl changes. Never committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(ARMTWIN_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/armtwin.idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
set(gen_sources)
foreach(idl ${ARMTWIN_IDL_FILES})
  get_filename_component(base ${idl} NAME_WE)
  set(outputs ${gen_dir}/${base}.h ${gen_dir}/${base}.cxx
              ${gen_dir}/${base}PubSubTypes.h ${gen_dir}/${base}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
    COMMAND ${FASTDDSGEN} -replace -d ${gen_dir} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${base}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${base}.cxx ${gen_dir}/${base}PubSubTypes.cxx)
endforeach()

add_library(armtwin_idl ${gen_sources})
add_library(armtwin::idl ALIAS armtwin_idl)
# SYSTEM: generated code is not ours to warn about. Included as
# "idl/armtwinPubSubTypes.h".
target_include_directories(armtwin_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(armtwin_idl PUBLIC fastcdr fastrtps)
