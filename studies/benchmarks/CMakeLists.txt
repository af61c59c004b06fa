find_package(benchmark REQUIRED)
add_executable(vrquad_bench_rules bench_rules.cpp)
target_link_libraries(vrquad_bench_rules PRIVATE vrquad::quadrature benchmark::benchmark vrquad_warnings)
set_target_properties(vrquad_bench_rules PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The casters on the issue's 256^3 / 512^2 / d = 1/1024 scene, samples/s. The packet caster's
# instruction set is this translation unit's (Eigen picks SSE2, AVX2 or AVX-512 at compile time),
# so VRQUAD_NATIVE compiles this target, and only it, for the build machine; the library and the
# tests keep the portable default and its numerics. (Inline functions this TU shares with the
# library, e.g. Grid::operator(), may then link from either copy; on the build machine both run.)
option(VRQUAD_NATIVE "Compile vrquad_bench_caster with -march=native" OFF)
add_executable(vrquad_bench_caster bench_caster.cpp)
target_link_libraries(vrquad_bench_caster PRIVATE vrquad::raycast benchmark::benchmark vrquad_warnings)
if(VRQUAD_NATIVE)
  target_compile_options(vrquad_bench_caster PRIVATE -march=native)
endif()
set_target_properties(vrquad_bench_caster PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
