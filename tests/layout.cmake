# The layout is the architecture (raycast/README.md, "Layout"): each part includes only the parts
# listed before it here, so data flows one way, problem -> casters and references -> verification
# -> external renderers, with the file formats beside them. Fails naming every include that
# crosses the line. Run as cmake -DSOURCE_DIR=... -P layout.cmake.
cmake_minimum_required(VERSION 3.25)
set(_parts
  "quadrature|"
  "raycast/problem|quadrature"
  "raycast/parallel.hpp|quadrature raycast/problem"
  "raycast/io|quadrature raycast/problem"
  "raycast/exact|quadrature raycast/problem raycast/parallel.hpp"
  "raycast/cast|quadrature raycast/problem raycast/parallel.hpp raycast/exact"
  "raycast/verify|quadrature raycast/problem raycast/parallel.hpp raycast/exact raycast/cast"
  "raycast/external|quadrature raycast/problem raycast/parallel.hpp raycast/exact raycast/cast raycast/verify raycast/io"
  "raycast/python|quadrature raycast/problem raycast/parallel.hpp raycast/exact raycast/cast raycast/verify raycast/io")
set(_crossings "")
set(_seen 0)
foreach(_entry ${_parts})
  string(REPLACE "|" ";" _entry "${_entry}")
  list(GET _entry 0 _part)
  list(LENGTH _entry _n)
  set(_allowed "")
  if(_n GREATER 1)
    list(GET _entry 1 _allowed)
    string(REPLACE " " ";" _allowed "${_allowed}")
  endif()
  if(IS_DIRECTORY ${SOURCE_DIR}/${_part})
    file(GLOB_RECURSE _files ${SOURCE_DIR}/${_part}/*.hpp ${SOURCE_DIR}/${_part}/*.cpp)
  else()
    set(_files ${SOURCE_DIR}/${_part})
  endif()
  foreach(_file ${_files})
    math(EXPR _seen "${_seen} + 1")
    file(STRINGS ${_file} _includes REGEX "^#include [<\"](vrquad/|\\.\\./)")
    foreach(_line ${_includes})
      string(REGEX REPLACE "^#include [<\"](vrquad/)?([^>\"]*)[>\"].*" "\\2" _target "${_line}")
      if(_target MATCHES "^${_part}(/|$)")
        continue()
      endif()
      set(_ok FALSE)
      foreach(_a ${_allowed})
        if(_target STREQUAL _a OR _target MATCHES "^${_a}/")
          set(_ok TRUE)
        endif()
      endforeach()
      if(NOT _ok)
        file(RELATIVE_PATH _rel ${SOURCE_DIR} ${_file})
        string(APPEND _crossings "\n  ${_rel} includes ${_target} (${_part} may include: ${_allowed})")
      endif()
    endforeach()
  endforeach()
endforeach()
if(_seen LESS 40)
  message(FATAL_ERROR "layout: only ${_seen} files found under ${SOURCE_DIR}; the parts moved?")
endif()
if(_crossings)
  message(FATAL_ERROR "layout: includes against the flow:${_crossings}")
endif()
message(STATUS "layout: ${_seen} files, every include follows the flow")
