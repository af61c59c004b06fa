foreach(args "table1;--levels;0" "table1;--precision;half" "nosuchcommand" "table1;--nosuchflag"
         "refinement;--quick;--out;${CMAKE_CURRENT_BINARY_DIR}/usage_refinement;--pairs=riemann/nosuchrule"
         "refinement;--quick;--out;${CMAKE_CURRENT_BINARY_DIR}/usage_refinement;--pairs=riemann")
  execute_process(COMMAND ${VRQUAD} ${args} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 2)
    message(FATAL_ERROR "vrquad ${args} exited with ${rc}, expected 2")
  endif()
endforeach()
