cmake_minimum_required(VERSION 3.25)
project(vrquad VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Discretization-error analysis of volume rendering integral quadratures")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VRQUAD_BUILD_STUDIES "Build the vrquad command-line studies" ON)
option(VRQUAD_BUILD_TESTS "Build the Catch2 test suite" ON)
option(VRQUAD_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(VRQUAD_BUILD_PYTHON "Build the Python package vrquad (pybind11)" ON)
option(VRQUAD_MPI "Distribute vrquad reproduce over MPI ranks (Open MPI) when launched by mpirun or srun" ON)
option(VRQUAD_WERROR "Treat warnings as errors" OFF)
option(VRQUAD_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VRQUAD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; with ASan and UBSan)" OFF)

# Sanitizers apply to every target of the build, so a report points into vrquad's own code with
# the libraries' calls checked too. UBSan aborts on the first report: a test cannot pass over one.
# -O2 -g1: line tables for the reports. At -O1 clang inlined neither Eigen's coefficient accessors
# nor the lane operators, whose by-value copies ASan then checked byte by byte: the sanitized
# mutation study spent a fifth of its time in such calls; -O2 compiled in the same time or less
# (clang 14: mutations.cpp 55 s against 62). The presets use clang:
# GCC 12 needs over 15 minutes for render.cpp (every rule pair instantiated) with ASan, clang 80 s.
# The packet kernel is compiled for the baseline instruction set only there (its one source, with
# lane-by-lane corner loads where AVX gathers), the one build that has a baseline kernel
# (VRQUAD_PACKET_BASELINE, raycast/cast/packet_rule.cpp): the release tests hold every instruction
# set's image to the one-ray caster's, and more copies of its units would add minutes to each
# sanitized build. The AVX-512 kernel alone in its place measured slower on both counts
# (2026-12-24, CI's fresh clone): the build 388 s against 335, the sanitized refinement study 379 s
# against 189 (clang's instrumented 512-bit loads).
if(VRQUAD_SANITIZE OR VRQUAD_FUZZ)
  set(VRQUAD_SANITIZERS -fsanitize=address,undefined)  # a program linking this build needs them too
  add_compile_options(${VRQUAD_SANITIZERS} -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O2 -g1)
  add_link_options(${VRQUAD_SANITIZERS})
  add_compile_definitions(HWY_COMPILE_ONLY_STATIC VRQUAD_PACKET_BASELINE=1)
endif()
if(VRQUAD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(VRQUAD_BUILD_STUDIES OFF CACHE BOOL "" FORCE)
  set(VRQUAD_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(VRQUAD_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
  set(VRQUAD_BUILD_PYTHON OFF CACHE BOOL "" FORCE)
endif()
# The Python module links the static libraries into a shared object: their code must be
# position-independent (-fPIC rather than Debian's default -fPIE).
# -fno-semantic-interposition lets GCC inline and call directly what -fPIC alone must leave
# interposable (clang does so by default); vrquad interposes nothing. vrquad bench --quick, 3 runs
# alternating with a build without -fPIC: geometric mean of the rows' rates 0.984 with -fPIC alone,
# 0.991 with the flag too (per run and row: 0.71 to 1.08, this machine's speed shifting).
if(VRQUAD_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
endif()

# All dependencies come from Debian 12 packages (see .ci/setup); nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)            # Boost.Math is header-only

include(GNUInstallDirs)
set(VRQUAD_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/vrquad)  # example scenes, the VTK adapter

# Warnings for our own targets only (never -ffast-math: compensated sums depend on IEEE order).
add_library(vrquad_warnings INTERFACE)
target_compile_options(vrquad_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${VRQUAD_WERROR}>:-Werror>)

# Headers are included as <vrquad/quadrature/...>; the build tree exposes the flat source folders
# under that prefix through a symlink, the install tree copies them there.
set(VRQUAD_BUILD_INCLUDE "${PROJECT_BINARY_DIR}/include")
file(MAKE_DIRECTORY "${VRQUAD_BUILD_INCLUDE}/vrquad")
foreach(part quadrature raycast)
  file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${part}" "${VRQUAD_BUILD_INCLUDE}/vrquad/${part}" SYMBOLIC)
endforeach()

add_subdirectory(quadrature)
add_subdirectory(raycast)
if(VRQUAD_BUILD_STUDIES)
  add_subdirectory(studies)
endif()
if(VRQUAD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VRQUAD_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

# Package export: find_package(vrquad) then link vrquad::quadrature and vrquad::raycast. The
# example scenes and the renderer adapters go to share/vrquad, where the installed vrquad looks for them.
include(CMakePackageConfigHelpers)
install(EXPORT vrquadTargets NAMESPACE vrquad:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrquad)
install(DIRECTORY studies/scenes/ DESTINATION ${VRQUAD_INSTALL_DATADIR}/scenes)
file(GLOB _vrquad_adapters studies/adapters/*.py)
install(PROGRAMS ${_vrquad_adapters} DESTINATION ${VRQUAD_INSTALL_DATADIR}/adapters)
configure_package_config_file(quadrature/vrquadConfig.cmake.in
  "${PROJECT_BINARY_DIR}/vrquadConfig.cmake" INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrquad
  PATH_VARS VRQUAD_INSTALL_DATADIR)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/vrquadConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/vrquadConfig.cmake" "${PROJECT_BINARY_DIR}/vrquadConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrquad)
