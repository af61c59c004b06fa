# The external-renderer protocol (raycast/external/external.hpp) end to end, with vrquad's own renderer as
# the external program and with a deliberately broken one (broken_renderer.sh).
#
# vrquad through the protocol must give the built-in path's E_i at every level, up to the
# read-back: each pixel moves by at most delta = 2^-24 (float32 rounding of I <= 1: exr, raw) or
# 0.5 / 65535 (png16), so a max-norm error E_i moves by at most delta against the known solution
# and 2 delta between consecutive images (eq. 46). verify.csv prints E_i to 6 significant digits,
# which adds up to 5e-6 relative per value. Both runs must PASS.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
set(self "${VRQUAD} render {scene} -o {image}")
# Pixel refinement needs rays without step error: exact rays (which the external renderer, being
# vrquad, honours), in perspective so that rays cross the field obliquely.
file(WRITE "${OUT}/pixel.json" [=[{
  "field": {"type": "xyz"},
  "camera": {"projection": "perspective", "center": [0.5, 0.5, 0], "window": [-0.5, 0.5, -0.5, 0.5], "focal": 2},
  "image": {"width": 16},
  "exact_rays": true
}
]=])

function(run expected_rc name)
  execute_process(COMMAND ${VRQUAD} verify ${ARGN} --out ${OUT}/${name} --no-images
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("[${name}] vrquad verify ${ARGN} -> ${rc}\n${out}${err}")
  if(NOT rc EQUAL expected_rc)
    message(FATAL_ERROR "[${name}] exited with ${rc}, expected ${expected_rc}")
  endif()
  set(out "${out}${err}" PARENT_SCOPE)
endfunction()

function(require name text regex)
  if(NOT text MATCHES "${regex}")
    message(FATAL_ERROR "[${name}] the output has nothing matching '${regex}'")
  endif()
endfunction()

function(require_pass name text)
  if(NOT text MATCHES "observed k = [-0-9.e+]+, expected k = [-0-9.e+]+: PASS")
    message(FATAL_ERROR "[${name}] no passing 'observed k' line")
  endif()
endfunction()

# A %.6g number (0.00591206, 1.2e-05, 5) in units of 1e-12, as an integer: CMake's math is
# integer-only. The errors here are below 1, so the result fits in 64 bits.
function(to_pico value result)
  if(NOT value MATCHES "^([0-9]+)(\\.([0-9]*))?(e([-+][0-9]+))?$")
    message(FATAL_ERROR "not a number: '${value}'")
  endif()
  set(digits "${CMAKE_MATCH_1}${CMAKE_MATCH_3}")
  string(LENGTH "${CMAKE_MATCH_3}" decimals)
  set(exponent 0)
  if(CMAKE_MATCH_5)
    set(exponent ${CMAKE_MATCH_5})
  endif()
  string(REGEX REPLACE "^0+([0-9])" "\\1" digits "${digits}")
  math(EXPR shift "${exponent} - ${decimals} + 12")
  if(shift GREATER_EQUAL 0)
    string(REPEAT "0" ${shift} zeros)
    set(digits "${digits}${zeros}")
  else()
    math(EXPR cut "0 - ${shift}")
    string(LENGTH "${digits}" n)
    if(cut GREATER_EQUAL n)
      set(digits 0)
    else()
      math(EXPR keep "${n} - ${cut}")
      string(SUBSTRING "${digits}" 0 ${keep} digits)
    endif()
  endif()
  math(EXPR out "${digits}")
  set(${result} ${out} PARENT_SCOPE)
endfunction()

# E_i (column 5 of verify.csv) of every level with one, in units of 1e-12.
function(errors_of csv result)
  file(STRINGS "${csv}" rows)
  list(REMOVE_AT rows 0)
  set(out "")
  foreach(row ${rows})
    string(REGEX MATCH "^[^,]*,[^,]*,[^,]*,[^,]*,([^,]*)," _ "${row}")  # empty cells: no list(GET)
    set(e "${CMAKE_MATCH_1}")
    if(NOT e STREQUAL "")
      to_pico("${e}" p)
      list(APPEND out ${p})
    endif()
  endforeach()
  set(${result} "${out}" PARENT_SCOPE)
endfunction()

# name | scene | refine | reference | channels | levels | format
set(cases
  "step_exr|xyz.json|step|exact|r|7|exr"
  "step_rgba_perspective_raw|perspective_rgb.json|step|none|rgba|6|raw"
  "grid_raw|random_grid.json|grid|exact|r|4|raw"
  "pixel_png16|${OUT}/pixel.json|pixel|exact|r|5|png16")
foreach(c ${cases})
  string(REPLACE "|" ";" c "${c}")
  list(GET c 0 name)
  list(GET c 1 scene)
  list(GET c 2 refine)
  list(GET c 3 reference)
  list(GET c 4 channels)
  list(GET c 5 levels)
  list(GET c 6 format)
  if(NOT IS_ABSOLUTE "${scene}")
    set(scene "${SCENES}/${scene}")
  endif()
  set(common ${scene} --refine ${refine} --reference ${reference} --channels ${channels} --levels ${levels})
  run(0 ${name}_builtin ${common})
  require_pass(${name}_builtin "${out}")
  run(0 ${name}_external ${common} --renderer "${self}" --image-format ${format})
  require_pass(${name}_external "${out}")
  errors_of("${OUT}/${name}_builtin/verify.csv" builtin)
  errors_of("${OUT}/${name}_external/verify.csv" external)
  list(LENGTH builtin n)
  list(LENGTH external n_external)
  math(EXPR measured "${levels} - 1")  # eq. 46 leaves the last level without an error
  if(reference STREQUAL "exact")
    set(measured ${levels})
  endif()
  if(NOT n EQUAL measured OR NOT n EQUAL n_external)
    message(FATAL_ERROR "[${name}] ${n} built-in and ${n_external} external errors, expected ${measured}")
  endif()
  set(delta 60000)  # 2^-24 = 5.96e-8, in 1e-12
  if(format STREQUAL "png16")
    set(delta 7630000)  # 0.5 / 65535 = 7.63e-6
  endif()
  if(reference STREQUAL "none")
    math(EXPR delta "2 * ${delta}")
  endif()
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    list(GET builtin ${i} a)
    list(GET external ${i} b)
    math(EXPR diff "${a} - ${b}")
    if(diff LESS 0)
      math(EXPR diff "0 - ${diff}")
    endif()
    math(EXPR bound "${delta} + (${a} + ${b}) / 200000")
    if(diff GREATER bound)
      message(FATAL_ERROR "[${name}] level ${i}: E = ${a} (built-in) and ${b} (external) x 1e-12 differ by more than ${bound}")
    endif()
  endforeach()
  foreach(f scene.json volume.nrrd stdout.txt stderr.txt)
    if(NOT EXISTS "${OUT}/${name}_external/renderer/level_0/${f}")
      message(FATAL_ERROR "[${name}] the protocol did not leave level_0/${f}")
    endif()
  endforeach()
endforeach()

# Fields without an exact volume and commands without {image} are refused before anything runs.
run(2 zcosxy ${SCENES}/eq50.json --renderer "${self}")
require(zcosxy "${out}" "z cos\\(xy\\) has no exact grid")
run(2 no_image ${SCENES}/xyz.json --renderer "${VRQUAD} render {scene}")
require(no_image "${out}" "must name the output image with \\{image\\}")

# A renderer that fails at level 0 leaves no level: exit 1 as for any failing renderer, and no
# figure (gnuplot refused the empty range and the run exited 3).
run(1 broken_at_0 ${SCENES}/xyz.json --renderer "test -z {image} || exit 4")
require(broken_at_0 "${out}" "level_0: the renderer exited with status 4")
require(broken_at_0 "${out}" "no verify.png: no error above 0 to plot")
if(out MATCHES "gnuplot" OR EXISTS "${OUT}/broken_at_0/verify.png")
  message(FATAL_ERROR "[broken_at_0] plotted an empty figure")
endif()

# Broken renderers: exit 1, the reason and its stderr named, levels 0-2 kept and fitted.
set(broken "${BROKEN} MODE ${VRQUAD} {scene} {image}")
foreach(c "crash|exited with status 3.*simulated crash while reading"
          "size|wrote an unreadable image: .*read_raw.*16368 bytes, expected 32 x 32 RGBA float32 = 16384"
          "none|exited 0 but wrote no image.*its stderr is empty"
          "nan|wrote a non-finite value at pixel 0, 0 channel R"
          "hang|ran past the timeout of 2 s and was killed.*broken_renderer: hanging")
  string(FIND "${c}" "|" at)
  string(SUBSTRING "${c}" 0 ${at} mode)
  math(EXPR at "${at} + 1")
  string(SUBSTRING "${c}" ${at} -1 regex)
  string(REPLACE "MODE" "${mode}" command "${broken}")
  run(1 broken_${mode} ${SCENES}/xyz.json --refine step --levels 6 --renderer "${command}" --image-format raw --timeout 2)
  require(broken_${mode} "${out}" "level_3: the renderer ${regex}")
  require(broken_${mode} "${out}" "the renderer FAILED, so the run fails; the 3 levels before it are above")
  require(broken_${mode} "${out}" "\n2 +0\\.125 +32x32")
  file(STRINGS "${OUT}/broken_${mode}/verify.csv" rows)
  list(LENGTH rows n)
  if(NOT n EQUAL 4)
    message(FATAL_ERROR "[broken_${mode}] verify.csv has ${n} lines, expected a header and the 3 levels kept")
  endif()
endforeach()
