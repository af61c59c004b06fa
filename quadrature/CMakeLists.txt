# vrquad::quadrature: header-only rules, order fitting and reference solutions for the VRI along
# one line. It knows nothing of rays, cameras or images.
add_library(vrquad_quadrature INTERFACE)
add_library(vrquad::quadrature ALIAS vrquad_quadrature)
set_target_properties(vrquad_quadrature PROPERTIES EXPORT_NAME quadrature)
target_compile_features(vrquad_quadrature INTERFACE cxx_std_20)
target_include_directories(vrquad_quadrature INTERFACE
  $<BUILD_INTERFACE:${VRQUAD_BUILD_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vrquad_quadrature INTERFACE Eigen3::Eigen Boost::headers)
install(TARGETS vrquad_quadrature EXPORT vrquadTargets)
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vrquad/quadrature
        FILES_MATCHING PATTERN "*.hpp")
