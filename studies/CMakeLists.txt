find_package(CLI11 REQUIRED)

add_executable(vrquad main.cpp certify.cpp report_card.cpp table1.cpp table1_cost.cpp render_verify.cpp refinement.cpp mutations.cpp mutations/table3.cpp mutations/field.cpp mutations/shading.cpp mutations/mesh.cpp stability.cpp tets.cpp tets_class2.cpp vtk.cpp shading.cpp bench.cpp reproduce.cpp support/output.cpp support/report.cpp support/ranks.cpp support/machine.cpp support/mesh_scene.cpp)
target_include_directories(vrquad PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# vrquad vtk and certify run the adapters of studies/adapters unless --adapter names another: the installed one (share/vrquad,
# found from the binary's own directory), else the source tree's.
file(RELATIVE_PATH _vrquad_data_from_bin "/${CMAKE_INSTALL_BINDIR}" "/${VRQUAD_INSTALL_DATADIR}")
target_compile_definitions(vrquad PRIVATE VRQUAD_ADAPTERS="${CMAKE_CURRENT_SOURCE_DIR}/adapters"
                           VRQUAD_DATA_FROM_BIN="${_vrquad_data_from_bin}" VRQUAD_VERSION="${PROJECT_VERSION}")
find_package(hwy 1.0 REQUIRED CONFIG)  # support/machine.cpp: the CPU's rates, per instruction set as the packet kernel
set_source_files_properties(support/machine.cpp PROPERTIES COMPILE_DEFINITIONS "${VRQUAD_HWY_DISABLED}")
target_link_libraries(vrquad PRIVATE vrquad::quadrature vrquad::raycast CLI11::CLI11 hwy::hwy vrquad_warnings)
# MPI (Open MPI, Debian's libopenmpi-dev) distributes vrquad reproduce over ranks
# (support/ranks.hpp); without it the same program runs every study in one process.
# The C API from C++: FindMPI's CXX component, without the C++ bindings MPI 3 removed.
if(VRQUAD_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(vrquad PRIVATE MPI::MPI_CXX)
  set_source_files_properties(support/ranks.cpp PROPERTIES COMPILE_DEFINITIONS VRQUAD_HAVE_MPI=1)
  set(VRQUAD_MPIEXEC ${MPIEXEC_EXECUTABLE} CACHE INTERNAL "mpirun, for tests/")
else()
  set(VRQUAD_MPIEXEC "" CACHE INTERNAL "mpirun, for tests/")
endif()
# The units that only orchestrate (flags, runs of the library's casters and verify, tables, files)
# are compiled at -O1 in a release build: their work is in the library, and -O3 spent some 30 CPU-s
# of a 5-minute build on 2 cores on them. Those with loops of their own stay at -O3: the Table 1 and
# stability rays, the cost tables and the bench's plain loop (what every speedup is measured
# against), the mutated casters. The sanitizer build compiles the flags, the runs of other
# programs, the reports and the mutation study's driver at -O0 (still instrumented): at its -O2
# they took 74 of its 840 CPU-s, 31 at -O0, and the sanitized studies ran as long (the refinement
# study 153 s against 152 at -O2; perf's top functions are the library's either way). The
# refinement study's own units, which run the suite's longest test, stay at -O2.
set_source_files_properties(main.cpp render_verify.cpp refinement.cpp mutations.cpp vtk.cpp shading.cpp reproduce.cpp
                            support/output.cpp support/report.cpp
                            PROPERTIES COMPILE_OPTIONS $<$<CONFIG:Release>:-O1>)
if(VRQUAD_SANITIZE)
  set_source_files_properties(main.cpp mutations.cpp vtk.cpp shading.cpp reproduce.cpp support/output.cpp support/report.cpp
                              PROPERTIES COMPILE_OPTIONS -O0)
endif()
set_target_properties(vrquad PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS vrquad)

if(VRQUAD_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
