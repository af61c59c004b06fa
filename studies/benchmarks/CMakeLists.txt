find_package(benchmark REQUIRED)
add_executable(vrquad_bench_rules bench_rules.cpp)
target_link_libraries(vrquad_bench_rules PRIVATE vrquad::quadrature benchmark::benchmark vrquad_warnings)
set_target_properties(vrquad_bench_rules PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The casters on the issue's 256^3 / 512^2 / d = 1/1024 scene, samples/s. The packet caster picks
# its instruction set at run time (raycast/cast/packet_rule.cpp), so this target is built like the library.
add_executable(vrquad_bench_caster bench_caster.cpp)
target_link_libraries(vrquad_bench_caster PRIVATE vrquad::raycast benchmark::benchmark vrquad_warnings)
set_target_properties(vrquad_bench_caster PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
