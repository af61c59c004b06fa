# vrquad::quadrature: the rules, order fitting and reference solutions for the VRI along one line.
# It knows nothing of rays, cameras or images. Headers, except the order fits (order_fit.cpp) and
# the Gauss-Legendre tables (gauss_legendre.cpp), compiled once because Boost.Math's Student-t and
# Gauss headers cost every including unit seconds, and the step refinement's loop and verdict
# (convergence.cpp), which each refined composition instantiated again.
add_library(vrquad_quadrature STATIC order_fit.cpp gauss_legendre.cpp convergence.cpp)
add_library(vrquad::quadrature ALIAS vrquad_quadrature)
# Position-independent, so that a consumer's shared library or Python module can link it.
set_target_properties(vrquad_quadrature PROPERTIES EXPORT_NAME quadrature POSITION_INDEPENDENT_CODE ON)
target_compile_features(vrquad_quadrature PUBLIC cxx_std_20)
target_include_directories(vrquad_quadrature PUBLIC
  $<BUILD_INTERFACE:${VRQUAD_BUILD_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vrquad_quadrature PUBLIC Eigen3::Eigen Boost::headers PRIVATE $<BUILD_INTERFACE:vrquad_warnings>)
install(TARGETS vrquad_quadrature EXPORT vrquadTargets)
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vrquad/quadrature
        FILES_MATCHING PATTERN "*.hpp")
