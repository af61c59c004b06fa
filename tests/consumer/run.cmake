# Installs the build tree to PREFIX, then builds and runs the consumer project against it.
file(REMOVE_RECURSE "${PREFIX}" "${PREFIX}-consumer")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S "${CONSUMER_SOURCE}" -B "${PREFIX}-consumer"
                        -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CONSUMER_CXX}
                        "-DCMAKE_CXX_FLAGS=${CONSUMER_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_FLAGS}" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${PREFIX}-consumer" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed: ${rc}")
endif()
execute_process(COMMAND "${PREFIX}-consumer/consumer" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the consumer failed: ${rc}")
endif()
# The Python package from the install, as Debian's python3 finds it (PYTHON: the build has it).
if(PYTHON)
  set(_site "${PREFIX}/lib/python3/dist-packages")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${_site} ${PYTHON} -c
                          "import sys, vrquad; assert vrquad.__file__.startswith(sys.argv[1]), vrquad.__file__; print(vrquad.render({'field': {'type': 'xyz'}, 'image': {'width': 2, 'height': 2}}).shape)"
                          "${_site}"
                  WORKING_DIRECTORY "${PREFIX}-consumer" RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "import vrquad from ${_site} failed: ${rc}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${_site} ${PYTHON} "${PREFIX}/share/vrquad/python/example.py"
                  WORKING_DIRECTORY "${PREFIX}-consumer" RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "the installed example.py failed: ${rc}")
  endif()
endif()
