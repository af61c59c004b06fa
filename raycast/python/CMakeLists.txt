# The Python package vrquad: the extension vrquad._core (pybind11) and the files around it. The build
# tree holds it in build/<preset>/python (PYTHONPATH=build/release/python), an install in
# <prefix>/lib/python3/dist-packages, where Debian's python3 looks.
# Debian's python3 (its headers from python3-dev, its numpy and matplotlib from python3-numpy and
# python3-matplotlib), not another python3 that comes first on PATH: -DPython3_EXECUTABLE=... chooses.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)
set(VRQUAD_PYTHON ${Python3_EXECUTABLE} CACHE INTERNAL "The python3 the bindings are built for (tests/ runs them with it)")

set(VRQUAD_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/vrquad)
# NO_EXTRAS: no link-time optimization of the module (the library it links is optimized already,
# and LTO would compile it again at link time).
pybind11_add_module(vrquad_python MODULE NO_EXTRAS bindings.cpp)
set_target_properties(vrquad_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${VRQUAD_PYTHON_DIR})
target_link_libraries(vrquad_python PRIVATE vrquad::raycast vrquad_warnings)
target_include_directories(vrquad_python PRIVATE ${VRQUAD_BUILD_INCLUDE})
# expected_order's dispatch passes the rules by value (GCC's note on 64-byte aligned arguments).
target_compile_options(vrquad_python PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
# integrate_vri's instances, one unit per inner rule of StepRules (integrate.hpp): each holds
# 7 outer rules x 4 transmittances x 3 summations, about 7 s of compiling.
math(EXPR _last "${VRQUAD_INNER_RULES} - 1")
foreach(rule RANGE ${_last})
  add_library(vrquad_python_rule_${rule} OBJECT integrate_rule.cpp)
  target_compile_definitions(vrquad_python_rule_${rule} PRIVATE VRQUAD_INNER_RULE=${rule})
  target_link_libraries(vrquad_python_rule_${rule} PRIVATE vrquad::quadrature vrquad_warnings)
  target_include_directories(vrquad_python_rule_${rule} PRIVATE ${VRQUAD_BUILD_INCLUDE})
  # GCC notes that the ABI of 64-byte aligned by-value arguments changed in GCC 4.6; internal to the unit.
  target_compile_options(vrquad_python_rule_${rule} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
  target_sources(vrquad_python PRIVATE $<TARGET_OBJECTS:vrquad_python_rule_${rule}>)
endforeach()

# The package's Python files are in package/, not in a folder named vrquad: a script run from this
# folder (example.py) would import that folder, which has no _core, instead of the built package.
set(_package package/__init__.py package/__init__.pyi package/py.typed)
foreach(file ${_package})
  get_filename_component(_name ${file} NAME)
  configure_file(${file} ${VRQUAD_PYTHON_DIR}/${_name} COPYONLY)
endforeach()
set(VRQUAD_PYTHON_INSTALL_DIR lib/python3/dist-packages/vrquad)
install(TARGETS vrquad_python LIBRARY DESTINATION ${VRQUAD_PYTHON_INSTALL_DIR})
install(FILES ${_package} DESTINATION ${VRQUAD_PYTHON_INSTALL_DIR})
install(FILES example.py DESTINATION ${VRQUAD_INSTALL_DATADIR}/python)
