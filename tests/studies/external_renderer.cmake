# The external-renderer protocol (raycast/external.hpp) end to end, with vrquad's own renderer as
# the external program and with a deliberately broken one (broken_renderer.sh).
#
# vrquad through the protocol must reach the built-in path's observed orders: the images differ
# only by the float32 (exr, raw) or 16-bit (png16) read-back, which moves E_i by <= 6e-8 or 1.5e-5
# against E_i >= 1e-3 in these runs, i.e. k by < 1e-2 (dk ~ dE/E / ln 2 over the fit window), so
# the orders are compared to 0.01 and both must PASS.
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

function(observed_order text result)
  if(NOT text MATCHES "observed k = ([-0-9.e+]+), expected k = [-0-9.e+]+: PASS")
    message(FATAL_ERROR "no passing 'observed k' line in:\n${text}")
  endif()
  set(${result} ${CMAKE_MATCH_1} PARENT_SCOPE)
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
  observed_order("${out}" k_builtin)
  run(0 ${name}_external ${common} --renderer "${self}" --image-format ${format})
  observed_order("${out}" k_external)
  # |k_external - k_builtin| <= 0.01, in integer hundredths of the printed values (CMake has no
  # floating-point math; the orders here are positive).
  foreach(v k_builtin k_external)
    string(REGEX REPLACE "^([0-9]+)$" "\\1.0" t "${${v}}")
    string(REGEX MATCH "^([0-9]+)\\.([0-9]?)([0-9]?)" _ "${t}")
    set(d1 "${CMAKE_MATCH_2}")
    set(d2 "${CMAKE_MATCH_3}")
    if(d1 STREQUAL "")
      set(d1 0)
    endif()
    if(d2 STREQUAL "")
      set(d2 0)
    endif()
    math(EXPR ${v}_h "${CMAKE_MATCH_1} * 100 + ${d1} * 10 + ${d2}")
  endforeach()
  math(EXPR diff "${k_external_h} - ${k_builtin_h}")
  if(diff GREATER 1 OR diff LESS -1)
    message(FATAL_ERROR "[${name}] external k = ${k_external}, built-in k = ${k_builtin}: not the same order")
  endif()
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

# Broken renderers: exit 1, the reason and its stderr named, levels 0-2 kept and fitted.
set(broken "${BROKEN} MODE ${VRQUAD} {scene} {image}")
foreach(c "crash|exited with status 3.*simulated crash while reading"
          "size|wrote an unreadable image: .*read_raw.*16368 bytes, expected 32 x 32 RGBA float32 = 16384"
          "none|exited 0 but wrote no image.*its stderr is empty"
          "nan|wrote a non-finite value at pixel 0, 0 channel R"
          "hang|ran past the timeout of 2.0+ s and was killed.*broken_renderer: hanging")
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
