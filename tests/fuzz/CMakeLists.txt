# libFuzzer targets (clang only: the "fuzz" preset). Each runs as a CTest test for FUZZ_SECONDS on
# a copy of its seed corpus in tests/fuzz/corpus/, so the corpus in the source tree stays as is.
# They link the file formats only (raycast/CMakeLists.txt), and the fuzz preset builds only them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "VRQUAD_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
endif()
# 30 s each, side by side on CI's two cores: a smoke run on every change (the parsers are small;
# a longer campaign: cmake --preset fuzz -DVRQUAD_FUZZ_SECONDS=500, cmake --build --preset fuzz and
# ctest --preset fuzz, whose timeout is 600 s a test).
set(VRQUAD_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under CTest")
foreach(target scene nrrd)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE vrquad_raycast_files)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${target}
           COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${target}>
                   -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                   -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/corpus-${target} -DSECONDS=${VRQUAD_FUZZ_SECONDS}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
endforeach()
