# Finds the SuiteSparse 5.x libraries Debian ships without CMake or pkg-config files.
# Components: cholmod klu umfpack spqr (each also pulls in suitesparseconfig).
# Defines imported targets SuiteSparse::<component> and SuiteSparse_FOUND.
find_path(SuiteSparse_INCLUDE_DIR NAMES SuiteSparse_config.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_config_LIBRARY NAMES suitesparseconfig)

set(_ss_required SuiteSparse_INCLUDE_DIR SuiteSparse_config_LIBRARY)
foreach(_c IN LISTS SuiteSparse_FIND_COMPONENTS)
  find_library(SuiteSparse_${_c}_LIBRARY NAMES ${_c})
  list(APPEND _ss_required SuiteSparse_${_c}_LIBRARY)
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(SuiteSparse REQUIRED_VARS ${_ss_required})

if(SuiteSparse_FOUND AND NOT TARGET SuiteSparse::config)
  add_library(SuiteSparse::config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::config PROPERTIES
    IMPORTED_LOCATION ${SuiteSparse_config_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${SuiteSparse_INCLUDE_DIR})
  foreach(_c IN LISTS SuiteSparse_FIND_COMPONENTS)
    add_library(SuiteSparse::${_c} UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::${_c} PROPERTIES
      IMPORTED_LOCATION ${SuiteSparse_${_c}_LIBRARY}
      INTERFACE_LINK_LIBRARIES SuiteSparse::config)
  endforeach()
endif()
