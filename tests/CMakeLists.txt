find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(vrquad_test_main OBJECT test_main.cpp)
find_package(hwy 1.0 REQUIRED CONFIG)  # its test mock of the CPU's instruction sets (test_main.cpp)
target_link_libraries(vrquad_test_main PUBLIC Catch2::Catch2 PRIVATE hwy::hwy)
# The tests check values, not speed: in a release build they are compiled at -O1 (the library they
# link stays at -O3, and without -ffast-math every level computes the same IEEE results). At -O3
# their 16 units took 165 CPU-s of a 5-minute build on 2 cores, a third of it instantiating
# integrate_vri for every rule pair on one lane and on sixteen; the binary runs for 13 s either way.
# Catch2's runner (test_main.cpp, all of Catch2's compiled code) was the largest: 21 s alone at -O3,
# 18 s at -O1; it is compiled at -O0 in every build (the sanitizer build's -O2 made it 40 s of
# clang's time, against 14 s at -O0, still instrumented).
set(VRQUAD_TEST_OPTIMIZATION $<$<CONFIG:Release>:-O1>)
target_compile_options(vrquad_test_main PRIVATE -O0)

add_executable(vrquad_tests
  quadrature/test_rules.cpp
  quadrature/test_lanes.cpp
  quadrature/test_lanes_rules.cpp
  quadrature/test_order_fit.cpp
  quadrature/test_table1.cpp
  quadrature/test_stability.cpp
  quadrature/test_segment.cpp
  raycast/test_io.cpp
  raycast/test_fields.cpp
  raycast/test_tetrahedra.cpp
  raycast/test_mesh_integrators.cpp
  raycast/test_gradient.cpp
  raycast/test_shading.cpp
  raycast/test_camera.cpp
  raycast/test_caster.cpp
  raycast/test_scene.cpp
  raycast/test_verify.cpp
  raycast/test_packet.cpp
  raycast/test_external.cpp
  raycast/test_exact.cpp
  raycast/test_reference_functions.cpp)
target_link_libraries(vrquad_tests PRIVATE vrquad_test_main vrquad::quadrature vrquad::raycast vrquad_warnings)
target_compile_options(vrquad_tests PRIVATE ${VRQUAD_TEST_OPTIMIZATION})
# What most of the 15 units include, parsed once: Catch2 and the casters' headers took 2 to 4 s of
# each unit.
target_precompile_headers(vrquad_tests PRIVATE <catch2/catch.hpp> <vrquad/quadrature/rules.hpp>
                          <vrquad/raycast/cast/caster.hpp> <vrquad/raycast/cast/render.hpp> <cmath> <filesystem> <limits>
                          <string> <vector>)
catch_discover_tests(vrquad_tests)
# The whole suite as on a CPU without AVX2 or AVX-512, where render() casts one ray at a time
# (13 s). Not in the sanitizer build: it compiles the portable kernel alone, which it then runs.
if(NOT VRQUAD_SANITIZERS)
  add_test(NAME unit_tests_without_avx2 COMMAND vrquad_tests)
  set_tests_properties(unit_tests_without_avx2 PROPERTIES ENVIRONMENT VRQUAD_TEST_CPU=baseline)
endif()

# The parts include one another in one direction only (layout.cmake).
add_test(NAME layout COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layout.cmake)

# The installed package works from another project: install to a scratch prefix, then configure,
# build and run tests/consumer against it.
# The consumer is compiled by the same compiler, and links the sanitizers' runtime when the
# installed library is sanitized.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DCONSUMER_CXX=${CMAKE_CXX_COMPILER} "-DCONSUMER_FLAGS=${VRQUAD_SANITIZERS}"
          $<$<BOOL:${VRQUAD_BUILD_PYTHON}>:-DPYTHON=${VRQUAD_PYTHON}>
          -DPREFIX=${PROJECT_BINARY_DIR}/test-install -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

# The Python bindings (tests/python, pytest): each against the vrquad program's result on the same
# input, their errors, the GIL and Ctrl-C, and the worked example.
if(VRQUAD_BUILD_PYTHON AND VRQUAD_BUILD_STUDIES)
  add_test(NAME python_bindings COMMAND ${VRQUAD_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_bindings PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VRQUAD=$<TARGET_FILE:vrquad>" COST 50)
endif()

if(VRQUAD_BUILD_STUDIES)
  add_test(NAME cli_help COMMAND vrquad --help)
  add_test(NAME cli_table1_help COMMAND vrquad table1 --help)
  add_test(NAME cli_bad_flag COMMAND vrquad table1 --levels 0)
  set_tests_properties(cli_bad_flag PROPERTIES WILL_FAIL ON)
  # Usage errors exit with status 2, exactly.
  add_test(NAME cli_usage_status COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad>
           -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/usage_status.cmake)
  # Scenes that name a .vtu mesh (read by VTK's reader, python3-vtk9): the example renders, and
  # bad meshes exit 2 naming the defect (issue 33).
  if(EXISTS /usr/lib/python3/dist-packages/vtkmodules)
    add_test(NAME cli_render_mesh COMMAND vrquad render ${PROJECT_SOURCE_DIR}/studies/scenes/tets.json
                                          -o ${CMAKE_CURRENT_BINARY_DIR}/mesh_render/tets.exr)
    add_test(NAME cli_bad_meshes COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad>
             -DMESHES=${CMAKE_CURRENT_SOURCE_DIR}/studies/meshes -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bad_meshes
             -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/bad_meshes.cmake)
  endif()
endif()

if(VRQUAD_BUILD_STUDIES)
  set(_scenes ${PROJECT_SOURCE_DIR}/studies/scenes)
  add_test(NAME cli_render_verify
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSCENES=${_scenes}
                   -DOUT=${PROJECT_BINARY_DIR}/test-results/render_verify -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/render_verify.cmake)
  add_test(NAME cli_external_renderer
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSCENES=${_scenes}
                   -DBROKEN=${CMAKE_CURRENT_SOURCE_DIR}/studies/broken_renderer.sh
                   -DOUT=${PROJECT_BINARY_DIR}/test-results/external_renderer
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/external_renderer.cmake)
  # vrquad certify (studies/certify.cpp). vrquad's own renderer, through the protocol, with both
  # rules and every capability: every test passes, and every defect class of the catalogue is
  # detected by some test of the battery in-process (none unreachable) and ruled out.
  set(_certify ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSTUDY=certify)
  set(_certify_script -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/study_quick.cmake)  # last: cmake reads no -D after -P
  add_test(NAME certify_vrquad
           COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/vrquad -DSTATUS=0 "-DFLAGS=--rules=riemann,trapezoid"
                   "-DFILES=report.md|report.html|certify.csv|classes.csv|junit.xml|convergence.png|traversal.png|errors.png"
                   "-DLINES=certify.csv=^test,refine,projection,rules,expected_order,observed_order,tolerance,margin,pass,failure$|classes.csv=^12,.*,ruled out,|classes.csv=^SH4,.*,ruled out,|junit.xml=<testsuite name=.vrquad certify|report.html=data:image/png.base64,"
                   "-DABSENT=classes.csv=,unreachable,|classes.csv=,found,|certify.csv=,false," ${_certify_script})
  # A stochastic renderer (issue 38): vrquad with a jittered start and its jittered rule, 8 seeds a
  # level, certifies clean by the mean image's order, the spread's and the bias's, and rules out a
  # jitter over a fixed length (JOF) and the jittered rule over half a step (JHS), which the same
  # battery finds through the protocol, JHS by its bias alone.
  if(NOT VRQUAD_SANITIZE)
    add_test(NAME certify_jitter_vrquad
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/jitter_vrquad -DSTATUS=0
                     "-DFLAGS=--seeds=8|--rules=riemann,trapezoid,jittered|--without=shading"
                     "-DLINES=certify.csv=^step par jittered,step,.*mean of 8 seeds|classes.csv=^JOF,.*,ruled out,|classes.csv=^JHS,.*,ruled out,"
                     "-DABSENT=certify.csv=,false," ${_certify_script})
    add_test(NAME certify_defect_JOF
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/defect_JOF -DSTATUS=1
                     "-DFLAGS=--seeds=8|--no-catalogue|--image-format=raw|--without=shading|--renderer=$<TARGET_FILE:vrquad> render --defect JOF {scene} -o {image}"
                     "-DLINES=certify.csv=^step par riemann,step,.*,false,$" ${_certify_script})
    add_test(NAME certify_defect_JHS
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/defect_JHS -DSTATUS=1
                     "-DFLAGS=--seeds=8|--no-catalogue|--image-format=raw|--without=shading,grid,pixel,cell,units|--rules=riemann,jittered|--renderer=$<TARGET_FILE:vrquad> render --defect JHS {scene} -o {image}"
                     "-DLINES=certify.csv=^step par jittered,step,.* bias [0-9.]* [^,]*,0.15,-[0-9.]*,false,$|certify.csv=^step par riemann,step,.*,true,$" ${_certify_script})
  endif()
  # Each catalogued defect driven through the protocol (`vrquad render --defect`) fails a test by
  # its measured order or traversal (a failure column left empty: not a renderer failure). The
  # unshaded defects without the shading tests, whose scenes they do not shade; shading's defects
  # must fail a shading test.
  # The sanitizer build runs certify_vrquad alone: the sweep below runs the same code 27 times more.
  if(VRQUAD_SANITIZE)
    set(_certify_ids "")
  else()
    set(_certify_ids 1 2 3 4 5 6 7 8 9 10 11 12 FP RCM ENT DIR ERT TEX LUT EXT SH1 SH2 SH3 SH4)
  endif()
  foreach(id ${_certify_ids})
    set(_found "certify.csv=,false,$")
    set(_without "|--without=shading")
    if(id MATCHES "^SH")
      set(_found "certify.csv=^shade [^,]*,step,[^,]*,[^,]*,2,-?[0-9][^,]*,[^,]*,[^,]*,false,$")
      set(_without "")
    endif()
    add_test(NAME certify_defect_${id}
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/defect_${id} -DSTATUS=1
                     "-DFLAGS=--rules=riemann,trapezoid|--no-catalogue|--image-format=raw${_without}|--renderer=$<TARGET_FILE:vrquad> render --defect ${id} {scene} -o {image}"
                     "-DLINES=${_found}" ${_certify_script})
  endforeach()
  # The controls: a numpy renderer (studies/adapters/numpy_render.py), Riemann only, correct in
  # ways vrquad is not (right sums, midpoints with steps of exactly d and a shorter last one,
  # float32), must certify; with the defect VTK's FP mapper has (the last partial step dropped) it
  # must not, and the traversal map must be what finds it: the orders can hide an O(d) defect.
  if(VRQUAD_PYTHON AND NOT VRQUAD_SANITIZE)
    set(_numpy "${VRQUAD_PYTHON} ${PROJECT_SOURCE_DIR}/studies/adapters/numpy_render.py")
    foreach(variant "right:--sample right" "mid_fixed:--sample mid --steps fixed" "float32:--dtype float32")
      string(REGEX REPLACE ":.*" "" _name "${variant}")
      string(REGEX REPLACE "^[^:]*:" "" _flags "${variant}")
      add_test(NAME certify_numpy_${_name}
               COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/numpy_${_name} -DSTATUS=0
                       "-DFLAGS=--without=shading|--no-catalogue|--image-format=raw|--renderer=${_numpy} ${_flags} {scene} {volume} {image}"
                       "-DABSENT=certify.csv=,false," ${_certify_script})
    endforeach()
    add_test(NAME certify_numpy_drop_last
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/numpy_drop_last -DSTATUS=1
                     "-DFLAGS=--without=shading|--image-format=raw|--renderer=${_numpy} --steps fixed --drop-last {scene} {volume} {image}"
                     "-DLINES=certify.csv=^traversal par,.*,false,$|certify.csv=^traversal persp,.*,false,$|classes.csv=^12,.*,found,"
                     ${_certify_script})
    # A first run as a new user makes it (issue 38): the numpy caster, which has no shading, without
    # --without shading. It refuses the three shading tests (exit 2); the verdict says so first, names
    # the flag, and counts the refusals apart from measured misses, of which there are none (a CMake
    # list splits at semicolons: "." stands for them below).
    add_test(NAME certify_numpy_refuses
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/numpy_refuses -DSTATUS=1
                     "-DFLAGS=--no-catalogue|--image-format=raw|--renderer=${_numpy} {scene} {volume} {image}"
                     "-DLINES=report.md=^..Verdict: FAIL..: The renderer refused every shade test .3.: if it has no shading, declare that with --without shading. 12 of 15 tests passed. 0 missed by what they measured. 3 refused by the renderer|certify.csv=^shade par,.*refused the scene .exit status 2."
                     ${_certify_script})
    # The same caster behind a wrapper that refuses perspective scenes: every persp test is
    # refused, its units test with its step test, and the verdict names --without perspective.
    add_test(NAME certify_refuses_perspective
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/refuses_perspective -DSTATUS=1
                     "-DFLAGS=--no-catalogue|--without=shading|--image-format=raw|--renderer=/bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/studies/refuse_perspective.sh {scene} ${_numpy} {scene} {volume} {image}"
                     "-DLINES=report.md=The renderer refused every persp test .6.: if it has no perspective, declare that with --without perspective. 6 of 12 tests passed. 0 missed|certify.csv=^units persp,units,.*refused the scene"
                     ${_certify_script})
  endif()

  # The report card, small (needs `.ci/setup vtk renderers web paraview`: every renderer's row is
  # checked; the sanitizer build leaves it out, as
  # it leaves out the VTK study): vrquad and the independent numpy caster certify clean (the exit
  # status; issue 37), at least five renderers
  # are on the card with their speed, no adapter refused or crashed on a test its capabilities
  # declare, and the findings and figures are in the report.
  if(NOT VRQUAD_SANITIZE)
    set(_card "report_card.csv=^renderer,test,refine,projection,expected_order,observed_order,margin,pass,failure$")
    set(_renderers vrquad vtk_fp vtk_gpu vtk_gpu_jitter yt vispy vtkjs niivue paraview)
    foreach(r ${_renderers})
      list(APPEND _card "report_card.csv=^${r},traversal par," "speed.csv=^${r},.*,[0-9][0-9.e+-]*,[0-9][0-9.e+-]*$"
                        "certify.md=^### ${r} ")
    endforeach()
    list(APPEND _card "speed.csv=^vrquad float32,.*,[0-9][0-9.e+-]*,[0-9][0-9.e+-]*$"  # vrquad's float32 kernel
                      "certify.md=^- Read in the source, not isolated by this run"
                      "certify.md=^Verdict: vrquad's renderer certifies clean, and so does the independent numpy caster"
                      "report_card.csv=^numpy,traversal par,.*,true," "certify.md=^### numpy "
                      "report.html=data:image/png.base64,")
    list(JOIN _card "|" _card)
    add_test(NAME study_certify_all
             COMMAND ${_certify} -DOUT=${PROJECT_BINARY_DIR}/test-results/certify/all -DSTATUS=0 "-DFLAGS=--all"
                     "-DFILES=report_card.csv|speed.csv|certify.md|report.html|vrquad/report.html|yt/traversal.png" "-DLINES=${_card}"
                     "-DABSENT=report_card.csv=^vrquad,.*,false,|report_card.csv=^numpy,.*,false,|report_card.csv=the renderer exited|report.html=missing image"
                     ${_certify_script})
    set_tests_properties(study_certify_all PROPERTIES COST 900 FIXTURES_SETUP certify_all)
  endif()

  # The studies end to end, each run once: README's main command in its quick form runs every
  # study (each must exit 0: its expectations met), and each study's checks below read the files it
  # wrote into OUT/STUDY. study_checks(STUDY FILES ... LINES FILE=REGEX ... ABSENT FILE=REGEX ...):
  # each file must exist, some line of FILE must match each LINES regex and none each ABSENT one.
  set(_files "")
  set(_lines "")
  set(_absent "")
  function(study_checks study)
    cmake_parse_arguments(PARSE_ARGV 1 A "" "" "FILES;LINES;ABSENT")
    foreach(kind files lines absent)
      string(TOUPPER ${kind} key)
      set(list ${_${kind}})
      foreach(entry ${A_${key}})
        list(APPEND list "${study}/${entry}")
      endforeach()
      set(_${kind} ${list} PARENT_SCOPE)
    endforeach()
  endfunction()
  # Table 1: every row passes and every file is written.
  study_checks(table1
    FILES table1.csv table1_convergence.csv table1_convergence.png pretable.csv cost.csv cost_curve.csv cost.png table1.md
    LINES "table1.csv=^inner,outer,.*expected_order,observed_order,.*paper_order.*,pass"
          "cost.csv=^inner,outer,seconds_to_1e-3,seconds_to_1e-6,seconds_to_1e-9,kernel,render_seconds_to_1e-3,render_seconds_to_1e-6,render_seconds_to_1e-9$" "cost.csv=^riemann,riemann,[^,]*,[^,]*,[^,]*,[A-Z0-9]+,[0-9]")
  # Fig. 7 for vrquad, small: every expected order met in both projections, every file written.
  study_checks(refinement
    FILES refinement.csv refinement_levels.csv refinement.png cost.csv cost.png refinement.md
    LINES "refinement.csv=^refine,projection,scene,inner,outer,.*expected_order,observed_order,.*pass"
          "refinement.csv=^step,parallel," "refinement.csv=^step,perspective," "refinement.csv=^grid,parallel,"
          "refinement.csv=^grid,perspective," "refinement.csv=^pixel,parallel," "refinement.csv=^pixel,perspective,"
          "cost.csv=^projection,inner,outer,kernel,"
          "cost.csv=^parallel,riemann,riemann,[A-Z0-9]+," "cost.csv=^parallel,riemann,trapezoid,[A-Z0-9]+,"
          "cost.csv=^perspective,gauss_legendre3,preintegrated,[A-Z0-9]+," "cost.csv=^parallel,riemann,monte_carlo,[A-Za-z0-9 ]+,")  # an ISA or "one ray" (render.cpp)
  # Table 3: every defect detected by vrquad's protocol, and no false alarm on the correct caster
  # (the study exits 1 otherwise); Table 3's own protocol misses exactly #9 to #12, as in the paper,
  # and of section 6.3's issues those its parallel step test cannot see (FP, RCM, ERT), and the
  # unnormalized perspective directions (DIR), which change only perspective rays, and an opacity
  # per unit of the box's extent (EXT), exact on its unit box: the scaled step test finds it. Shading's defects
  # (SH1 to SH4) are found by the shading tests, which only shaded renderers take.
  set(_detected "[^,]*,[^,]*,[^,]*,[^,]*,[^,]*,[^,]*,yes,")
  set(_missed_by_paper "[^,]*,[^,]*,[^,]*,[^,]*,no,[^,]*,yes,")
  set(_mutation_lines "mutations.csv=^defect,.*detected,.*k_paper_protocol,.*k_full_protocol")
  foreach(id 1 2 3 4 5 6 7 8 TEX ENT SH1 SH2 SH3 SH4)
    list(APPEND _mutation_lines "mutations.csv=^${id},${_detected}")
  endforeach()
  foreach(id 9 10 11 12 FP RCM ERT DIR EXT)
    list(APPEND _mutation_lines "mutations.csv=^${id},${_missed_by_paper}")
  endforeach()
  # The tetrahedral walk's defects (studies/mutations/mesh.cpp), each detected by the mesh protocol,
  # the edge-stopping walk (TFC) by its traversal test alone.
  list(APPEND _mutation_lines "mutations_mesh.csv=^walk,[^,]*,,,," "mutations_mesh.csv=^TFC,[^,]*,[^,]*,yes,traversal,"
       "mutations_mesh.csv=^TBW,[^,]*,[^,]*,yes," "mutations_mesh.csv=^TSL,[^,]*,[^,]*,yes,")
  study_checks(mutations FILES mutations.csv mutations_mesh.csv mutations.md mutations.png LINES ${_mutation_lines})
  # The hard cases: every policy within its stated criteria, every expected order met, and the
  # precision floors where the analysis puts them (plain float sums and 15-bit fixed point floor early).
  study_checks(stability
    FILES stability.csv stability_orders.csv stability_levels.csv stability_kernel.csv stability.png stability_kernel.png stability.md
    LINES "stability.csv=^case,precision,summation,transmittance,min_error,step_at_min,.*stable$"
          "stability_kernel.csv=^parallel,riemann,float,1,.*,yes,met$" "stability_kernel.csv=^perspective,trapezoid,float,2,.*,yes,met$"
          "stability_orders.csv=^jumps,.*,1,.*,met$" "stability_orders.csv=^underflow,.*,met$"
          "stability.csv=^underflow,double,compensated,exp,.*,yes$"
    ABSENT "stability.csv=,NO," "stability.csv=,NO$" "stability_orders.csv=MISSED" "stability_kernel.csv=MISSED")
  # Tetrahedral meshes (issue 33): every control met (the exit status) in both projections and on
  # both meshes, each refinement there, the exact rule at rounding under red refinement; every VTK
  # path rendered (needs `.ci/setup vtk`; not in the sanitizer build, as the VTK study).
  if(NOT VRQUAD_SANITIZE)
    study_checks(tets
      FILES tets.csv tets_levels.csv tets_class2.csv tets.png tets.md
      LINES "tets.csv=^renderer,integrator,refine,projection,mesh,expected_order,observed_order,fit_levels,pass,role,failure$"
            "tets.csv=^vrquad,marched riemann/riemann,step,parallel,kuhn6,1,.*,true,control,"
            "tets.csv=^vrquad,marched trapezoid/trapezoid,step,perspective,five5,2,.*,true,control,"
            "tets.csv=^vrquad,homogeneous,mesh,perspective,kuhn6,1,.*,true,control,"
            "tets.csv=^vrquad,exact,mesh,parallel,five5,exact,exact,3,true,control,"
            "tets.csv=^vrquad,exact,mesh_sampled,perspective,kuhn6,>= 2,.*,true,control,"
            "tets.csv=^vrquad,exact,pixel,parallel,kuhn6,1,.*,true,control,"
            "tets.csv=^vrquad,homogeneous,mesh,perspective,tetgen_L,1,.*,true,control,"
            "tets.csv=^vtk projected,vtk projected,mesh,parallel,tetgen_L,1,"
            "tets.md=^## What we found" "tets.csv=^vtk raycast_linear,vtk raycast_linear,mesh,parallel,kuhn6,"
            "tets.csv=^vtk projected,vtk projected,mesh,perspective,kuhn6,1,[0-9.-]+,3,.*,subject,$"
            "tets_class2.csv=^[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.e-]+,true,[0-9.e-]+,[0-9.e-]+,[1-9][0-9]*,$"
            "tets.md=^## Projected tetrahedra's class 2, alone"
            "tets.csv=^vrquad,exact,traversal,parallel,kuhn6_axis,exact,exact,1,true,control,$"
            "tets.csv=^vtk projected,vtk projected,traversal,parallel,kuhn6_axis,"
      # Every VTK render of the mesh rows worked (the traversal rows' rays along faces crash one
      # path, a finding).
      ABSENT "tets.csv=,false,control," "tets.csv=^[^,]*,[^,]*,mesh,.*,subject,.")
    list(APPEND _lines "report.md=^## vrquad tets" "report.md=^- met: tets, vrquad pixel refinement, perspective"
                       "report.md=^- met: tets, vrquad's model of projected tetrahedra's class-2 thick vertex")
  endif()
  # VTK 9.1's mappers through the external-renderer protocol (needs `.ci/setup vtk`): vrquad's
  # control runs meet their orders and every mapper render succeeds (the study's exit status);
  # both mappers appear in every table, with no renderer failure recorded. The sanitizer build
  # leaves the study out: its time is VTK's, Python's and Xvfb's, which are not instrumented, and
  # vrquad's side of the protocol is checked under the sanitizers by cli_external_renderer. The
  # sanitizer build leaves out the bench too: its rates would be the sanitizers', and its one check,
  # every vectorized image against the generic caster's, is test_packet.cpp's on every composition
  # (47 of the sanitized suite's 352 s, the suite's critical path).
  # The report card (certify --all) is not a stage of the quick reproduce here: it runs once, as
  # study_certify_all below, rather than twice more (this run and the MPI run).
  set(_reproduce_flags "--skip=certify")
  if(VRQUAD_SANITIZE)
    # Sanitized, the refinement study took 111 of the quick reproduce's 161 s, and the reproduce was
    # the whole suite's critical path (2026-12-24): it runs as a test of its own, beside the others.
    set(_reproduce_flags "--skip=vtk,shading,bench,certify,refinement,tets")
    set(_refinement_files "")
    set(_refinement_lines "")
    foreach(kind files lines)
      foreach(entry ${_${kind}})
        if(entry MATCHES "^refinement/(.*)")
          list(APPEND _refinement_${kind} "${CMAKE_MATCH_1}")
        endif()
      endforeach()
      list(FILTER _${kind} EXCLUDE REGEX "^refinement/")
    endforeach()
    list(JOIN _refinement_files "|" _refinement_files)
    list(JOIN _refinement_lines "|" _refinement_lines)
    # Five of the 49 rule pairs: the four cost.csv's lines name and jittered's own; with both
    # projections and Fig. 7's runs: orders 1, 2 and 6, pre-integration, both stochastic rules with
    # seeds, each on its finest steps. The 49 pairs took 167 of the study's 169 s sanitized (Fig. 7's runs
    # alone 1.5 s; 2026-12-25), the sanitized suite's critical path; every pair is rendered under
    # the sanitizers by both casters in test_packet.cpp, and all 49 pairs' orders are checked in the
    # release build.
    add_test(NAME study_refinement_quick
             COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSTUDY=refinement -DOUT=${PROJECT_BINARY_DIR}/test-results/refinement
                     "-DFLAGS=--pairs=riemann/riemann,riemann/trapezoid,gauss_legendre3/preintegrated,riemann/monte_carlo,jittered/jittered"
                     "-DFILES=${_refinement_files}" "-DLINES=${_refinement_lines}" -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/study_quick.cmake)
    set_tests_properties(study_refinement_quick PROPERTIES COST 1100)
  else()
    study_checks(vtk
      FILES vtk.csv vtk_levels.csv traversal.csv speed.csv vtk.png traversal.png errors.png vtk.md
      LINES "vtk.csv=^renderer,refine,projection,field,expected_order,observed_order,fit_levels,pass,role,failure$"
            "vtk.csv=^fp,step,perspective,xyz 33.3,1," "vtk.csv=^gpu,pixel,parallel,xyz 2.3,1,"
            "traversal.csv=^fp,perspective," "traversal.csv=^gpu,parallel,"
            "speed.csv=^fp,64.3,256.2,.*,[0-9.e+-]+$" "speed.csv=^gpu,64.3,256.2,.*,[0-9.e+-]+$"
      ABSENT "vtk.csv=level_[0-9]+:" "vtk.csv=,false,control,")
    list(APPEND _files vtk.log)
    # The shaded VRI: vrquad's controls met (the study's exit status), and VTK's shaded runs and
    # term probes recorded for both mappers.
    study_checks(shading
      FILES shading.csv probes.csv shading.png errors.png probes.png shading.md
      LINES "shading.csv=^renderer,refine,projection,scene,estimator,rules,expected_order,observed_order,fit_levels,pass,role,failure$"
            "shading.csv=^vrquad,step,parallel,xyz diffuse,analytic,trapezoid/trapezoid/exp,2,"
            "shading.csv=^vrquad,step,perspective,jumps 8.3,analytic,trapezoid/trapezoid/exp,1,"
            "shading.csv=^vrquad,grid,parallel,eq. 50 resampled,central_differences,"
            "shading.csv=^vrquad,grid,perspective,trilinear resampled,interpolant_differences,.*,true,control,"
            "shading.csv=^vrquad,step,parallel,xyz diffuse,analytic,simpson/simpson/exp,2,.*,observation,"
            "shading.csv=^fp,step,perspective,.xyz diffuse, light reversed.,its own," "shading.csv=^gpu,pixel,parallel,"
            "probes.csv=^fp,diffuse,reversed," "probes.csv=^gpu,ambient,as given,"
      ABSENT "shading.csv=,false,control,")
    list(APPEND _files shading.log)
    list(APPEND _lines "report.md=^## vrquad shading" "report.md=^- met: shading, vrquad grid refinement, parallel"
         "report.md=^- finding .*: shading, VTK vtkGPUVolumeRayCastMapper step refinement")
    list(APPEND _lines "report.md=^## vrquad vtk" "report.md=^- met: VTK study control, vrquad pixel refinement, perspective"
         "report.md=^- finding .*: VTK vtkFixedPointVolumeRayCastMapper step refinement"
         "report.md=^- finding .*: VTK vtkGPUVolumeRayCastMapper grid refinement")
    # What each composition costs: a row per composition and projection with its instruction set,
    # the plain loop beside them, riemann x riemann on a vectorized kernel (its instruction set in
    # capitals; "baseline" is the generic caster), pre-integration too, i.i.d. Monte Carlo on either
    # (packets on AVX2 and AVX-512: render_vectorized). The study fails only when a
    # vectorized image is wrong.
    study_checks(bench
      FILES bench.csv bench_float.csv bench.md bound.csv
      LINES "bench.csv=^composition,projection,isa,samples_per_s_core,scalar_samples_per_s_core,speedup,vs_plain_loop$"
            "bound.csv=^resource,per_sample,machine_per_s,ns_per_sample$" "bound.csv=^bound .the slowest resource.,,,[0-9]"
            "bench.md=of the machine's bound .[0-9.e+]+ samples/s, set by "
            "bench.csv=^plain_loop,parallel," "bench.csv=^plain_loop,perspective,"
            "bench.csv=^riemann/riemann/exp,parallel,[A-Z0-9]+,"
            "bench.csv=^preintegrated/preintegrated/product,perspective,[A-Z0-9]+,"
            "bench.csv=^monte_carlo/monte_carlo/exp,parallel,[A-Za-z0-9 ]+,"  # an ISA, or "one ray"
            "bench.csv=^riemann/riemann/exp shaded central_differences,perspective,[A-Z0-9]+,"  # the packet kernel
            "bench_float.csv=^composition,projection,isa,float_samples_per_s_core,double_samples_per_s_core,float_speedup,max_difference,rounding_bound$"
            "bench_float.csv=^trapezoid/trapezoid/exp,perspective,[A-Z0-9]+,")
    # (--quick times rules paired with themselves; the mixed pairs' kernel is held to the generic
    # caster by test_packet.cpp.)
    list(APPEND _files bench.log)
    list(APPEND _lines "report.md=^## vrquad bench")
  endif()
  # The report, with its figures embedded in the HTML: a met line for every expectation and no
  # MISSED one, every study's section and log.
  list(APPEND _files report.md report.html table1.log mutations.log stability.log)
  if(NOT VRQUAD_SANITIZE)
    list(APPEND _files refinement.log)
  endif()
  list(APPEND _lines "report.md=^- met: Table 1, riemann x riemann")
  if(NOT VRQUAD_SANITIZE)
    list(APPEND _lines "report.md=^- met: Fig. 7 pixel refinement")
  endif()
  list(APPEND _lines
       "report.md=^- met: Table 3, defect 12" "report.md=^## vrquad mutations" "report.md=^## vrquad stability"
       "report.html=data:image/png.base64,")
  list(APPEND _absent "report.md=MISSED" "report.html=missing image")
  list(JOIN _files "|" _files)
  list(JOIN _lines "|" _lines)
  list(JOIN _absent "|" _absent)
  add_test(NAME study_reproduce_quick
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSTUDY=reproduce -DOUT=${PROJECT_BINARY_DIR}/test-results/reproduce
                   "-DFILES=${_files}" "-DLINES=${_lines}" "-DABSENT=${_absent}" "-DFLAGS=${_reproduce_flags}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/study_quick.cmake)
  # The MPI sweep (studies/support/ranks.hpp): the same CSV cells and expectations as the
  # one-process run above, whose output is its reference (a fixture: it runs after it), over 2 ranks
  # for three of vrquad's own studies (compare_runs.py --skipped names the rest): mutations on rank
  # 0, stability and bench on rank 1, which sends rank 0 both (schedule(): each study runs whole on
  # one rank, so which studies ride the sweep does not change what a transfer carries). Runs over
  # 2, 3 and 4 ranks were here, then one over 3 for five studies: 74 s of the release suite's 492
  # (1313e84), whose work bounds it on 2 cores; the three cheapest over 2 ranks take 40 s. What
  # that leaves out: rank 0 gathering from more than one rank (the loop over senders runs once).
  set_tests_properties(study_reproduce_quick PROPERTIES FIXTURES_SETUP reproduce_quick)
  if(VRQUAD_MPIEXEC AND VRQUAD_PYTHON AND NOT VRQUAD_SANITIZE)  # its --skip list is the release build's
    foreach(ranks 2)
      add_test(NAME study_reproduce_mpi_${ranks}
               COMMAND ${CMAKE_COMMAND} -DMPIEXEC=${VRQUAD_MPIEXEC} -DRANKS=${ranks} -DVRQUAD=$<TARGET_FILE:vrquad>
                       "-DFLAGS=${_reproduce_flags},table1,refinement,vtk,shading,tets" -DSKIPPED=table1,refinement,vtk,shading,tets
                       -DOUT=${PROJECT_BINARY_DIR}/test-results/reproduce_mpi_${ranks}
                       -DREFERENCE=${PROJECT_BINARY_DIR}/test-results/reproduce -DPYTHON=${VRQUAD_PYTHON}
                       -DCOMPARE=${CMAKE_CURRENT_SOURCE_DIR}/studies/compare_runs.py
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/reproduce_mpi.cmake)
      set_tests_properties(study_reproduce_mpi_${ranks} PROPERTIES FIXTURES_REQUIRED reproduce_quick RESOURCE_LOCK mpi
                           ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" COST 900)
    endforeach()
  endif()
  # VTK's GPU mapper with UseJittering, as the report card certifies it: visible and the same in
  # every render (tests/studies/test_vtk_jitter.py).
  find_program(VRQUAD_XVFB Xvfb)
  if(VRQUAD_PYTHON AND VRQUAD_XVFB AND EXISTS /usr/lib/python3/dist-packages/vtkmodules AND NOT VRQUAD_SANITIZE)
    add_test(NAME vtk_gpu_jitter COMMAND ${VRQUAD_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/studies/test_vtk_jitter.py)
    # VTK's unstructured paths on a tiny mesh that VTK wrote (tests/studies/test_vtk_unstructured.py).
    add_test(NAME vtk_unstructured_adapter
             COMMAND ${VRQUAD_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/studies/test_vtk_unstructured.py)
  endif()
  # The X server VTK's adapter renders on: a cookie of its own, and gone with its process
  # (tests/studies/test_x_server.py).
  if(VRQUAD_PYTHON AND VRQUAD_XVFB AND NOT VRQUAD_SANITIZE)
    add_test(NAME x_server COMMAND ${VRQUAD_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/studies/test_x_server.py)
  endif()
  # The reports in a real browser (issue 38): the reproduce's report.html and the report card's,
  # opened in Debian's Chromium by studies/web/check_pages.mjs (playwright-core; `.ci/setup web`),
  # fail on a console error, a resource that does not load or an image that does not decode; the
  # screenshots stay in test-results/browser. Each report embeds its figures, more than 5.
  find_program(VRQUAD_NODE node)
  if(VRQUAD_NODE AND EXISTS ${PROJECT_SOURCE_DIR}/studies/web/node_modules/playwright-core AND EXISTS /usr/lib/chromium/chromium
     AND NOT VRQUAD_SANITIZE)
    add_test(NAME report_in_browser
             COMMAND ${VRQUAD_NODE} ${PROJECT_SOURCE_DIR}/studies/web/check_pages.mjs --shots ${PROJECT_BINARY_DIR}/test-results/browser
                     --min-images 5 ${PROJECT_BINARY_DIR}/test-results/reproduce/report.html
                     ${PROJECT_BINARY_DIR}/test-results/certify/all/report.html)
    set_tests_properties(report_in_browser PROPERTIES FIXTURES_REQUIRED "reproduce_quick;certify_all")
    # The browser adapters on closed-form images (tests/studies/test_web_adapters.py): a constant
    # medium exact to float32 in vtk.js and in NiiVue (with NiiVue's step, alpha and blend), the
    # same seed the same image and another seed another, faint samples dropped as vtk.js drops
    # them, and the refusals.
    if(EXISTS ${PROJECT_SOURCE_DIR}/studies/web/node_modules/@kitware/vtk.js AND EXISTS ${PROJECT_SOURCE_DIR}/studies/web/node_modules/@niivue/niivue)
      add_test(NAME web_adapters COMMAND ${VRQUAD_PYTHON} -m pytest -q -p no:cacheprovider
                                         ${CMAKE_CURRENT_SOURCE_DIR}/studies/test_web_adapters.py)
    endif()
  elseif(NOT VRQUAD_SANITIZE)
    message(STATUS "vrquad: the reports' browser test is left out: bash .ci/setup web installs Chromium and playwright-core")
  endif()
  # A fresh build has no timings for CTest to order by, and would start the longest tests last
  # (they are declared last) with the other core idle: COST starts them first.
  set_tests_properties(study_reproduce_quick PROPERTIES COST 1000)
  set_tests_properties(cli_external_renderer PROPERTIES COST 100)
endif()
