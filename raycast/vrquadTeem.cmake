# find_package(Teem) for vrquad::raycast (NRRD volumes), used by its build and by the installed
# package's vrquadConfig.cmake. Debian's Teem export points the imported target at the package's
# build tree (/build/teem-*/...); where that path is missing, the installed library is used instead.
find_package(Teem REQUIRED CONFIG)
get_target_property(_vrquad_teem_location teem IMPORTED_LOCATION_RELWITHDEBINFO)
if(NOT EXISTS "${_vrquad_teem_location}")
  find_library(VRQUAD_TEEM_LIBRARY teem HINTS "${Teem_ROOT_DIR}/lib" REQUIRED)
  set_target_properties(teem PROPERTIES IMPORTED_LOCATION "${VRQUAD_TEEM_LIBRARY}"
                        IMPORTED_LOCATION_RELWITHDEBINFO "${VRQUAD_TEEM_LIBRARY}")
endif()
