# vrquad::raycast: fields, transfer functions, cameras, casters (headers), and the file formats
# (OpenEXR and PNG images, NRRD volumes, JSON scenes) compiled into one library.
# It uses quadrature/; nothing in quadrature/ uses it.
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/vrquadTeem.cmake)  # find_package(Teem), mended; installed for the package's users too
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(hwy 1.0 REQUIRED CONFIG)  # Google Highway: the packet kernel per instruction set, chosen at run time

# The file formats alone (scenes, volumes, images): all the fuzz targets link, so the fuzz build
# compiles three units instead of the casters' thirty.
add_library(vrquad_raycast_files OBJECT io/image_io.cpp io/volume_io.cpp io/mesh_io.cpp io/scene_file.cpp problem/field.cpp problem/scene.cpp
            problem/tetrahedra.cpp)
target_include_directories(vrquad_raycast_files PUBLIC $<BUILD_INTERFACE:${VRQUAD_BUILD_INCLUDE}>)
target_link_libraries(vrquad_raycast_files
  PUBLIC vrquad::quadrature nlohmann_json::nlohmann_json
  PRIVATE OpenEXR::OpenEXR PNG::PNG teem vrquad_warnings)

add_library(vrquad_raycast STATIC $<TARGET_OBJECTS:vrquad_raycast_files> cast/render.cpp cast/packet.cpp exact/exact.cpp exact/reference_functions.cpp exact/tetrahedra_exact.cpp
            verify/verify.cpp external/external.cpp external/process.cpp)
add_library(vrquad::raycast ALIAS vrquad_raycast)
set_target_properties(vrquad_raycast PROPERTIES EXPORT_NAME raycast)
target_include_directories(vrquad_raycast PUBLIC
  $<BUILD_INTERFACE:${VRQUAD_BUILD_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# A static library: its private dependencies are linked by whoever links it (vrquadConfig.cmake
# finds them).
target_link_libraries(vrquad_raycast
  PUBLIC vrquad::quadrature nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenEXR::OpenEXR PNG::PNG teem hwy::hwy $<BUILD_INTERFACE:vrquad_warnings>)
# Units that read and write files or drive other processes are compiled at -O1 in a release build:
# their time is the files' and the processes'. The four took 23 CPU-s at -O3 and 18 at -O1 (two
# builds on this 2-core machine; nlohmann-json's parser in the scene reader 10.3 s and 7.4 s).
set_source_files_properties(io/scene_file.cpp io/image_io.cpp external/external.cpp external/process.cpp
                            PROPERTIES COMPILE_OPTIONS $<$<CONFIG:Release>:-O1>)
install(TARGETS vrquad_raycast EXPORT vrquadTargets)
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vrquad/raycast FILES_MATCHING PATTERN "*.hpp")
install(FILES vrquadTeem.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrquad)
# The generic caster's instances, one translation unit per inner rule of StepRules (render_rule.hpp).
set(VRQUAD_INNER_RULES 7)
target_compile_definitions(vrquad_raycast PRIVATE VRQUAD_INNER_RULES=${VRQUAD_INNER_RULES})
math(EXPR _last "${VRQUAD_INNER_RULES} - 1")
# The packet kernel's instruction sets (packet.hpp): AVX-512 and AVX2 (the baseline's copy is a stub,
# packet_rule.cpp, but in the sanitizer build). SSSE3 and SSE4 would add two more copies for the CPUs that lack AVX2.
set(VRQUAD_HWY_DISABLED "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_SSE4)")
set(VRQUAD_HWY_DISABLED ${VRQUAD_HWY_DISABLED} PARENT_SCOPE)  # studies/support/machine.cpp measures the same ISAs
target_compile_definitions(vrquad_raycast PRIVATE ${VRQUAD_HWY_DISABLED})
# The rules (indices of StepRules) whose pair with itself has a fused unit: packet::FusedRules; and
# those of them with a float32 unit too: packet::FloatRules.
set(VRQUAD_FUSED_RULES 0 1 3 5)
set(VRQUAD_FLOAT_RULES 0 1)
foreach(rule RANGE ${_last})
  # The one-ray caster's instances with this inner rule (render_rule.hpp), unshaded and shaded, and the packet kernel's
  # with it as outer rule (packet_rule.cpp): with any inner rule through a table (mixed) and, for
  # the fused rules, paired with itself inlined (fused).
  set(_parts render render_shaded packet_mixed)
  if(rule IN_LIST VRQUAD_FUSED_RULES)
    list(APPEND _parts packet packet_shaded)  # the fused unit, and the same shaded
  endif()
  if(rule IN_LIST VRQUAD_FLOAT_RULES)
    list(APPEND _parts packet_float)  # the fused unit in floats
  endif()
  foreach(part ${_parts})
    string(REGEX REPLACE "_(mixed|shaded|float)$" "" _source ${part})
    set(_mixed 0)
    set(_shaded 0)
    set(_float 0)
    if(part STREQUAL "packet_mixed")
      set(_mixed 1)
    elseif(part MATCHES "_shaded$")
      set(_shaded 1)
    elseif(part MATCHES "_float$")
      set(_float 1)
    endif()
    add_library(vrquad_${part}_rule_${rule} OBJECT cast/${_source}_rule.cpp)
    target_compile_definitions(vrquad_${part}_rule_${rule} PRIVATE VRQUAD_INNER_RULE=${rule} VRQUAD_PACKET_MIXED=${_mixed} VRQUAD_SHADED=${_shaded}
                               VRQUAD_FLOAT=${_float}
                               ${VRQUAD_HWY_DISABLED})
    target_link_libraries(vrquad_${part}_rule_${rule} PRIVATE vrquad::quadrature nlohmann_json::nlohmann_json hwy::hwy vrquad_warnings)
    target_include_directories(vrquad_${part}_rule_${rule} PRIVATE ${VRQUAD_BUILD_INCLUDE})
    # GCC notes, for every function taking AVX vectors by value, that GCC 4.6 changed how they are
    # passed; these are internal to the unit, so nothing compiled elsewhere can disagree. And it
    # warns that the step's sample cache (vri.hpp) may be read uninitialized, at a lane comparison
    # of lanes.hpp inlined into the kernel, where vri.hpp's own pragma for that warning does not
    # reach: the cache is read only below its fill mark.
    target_compile_options(vrquad_${part}_rule_${rule} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi -Wno-maybe-uninitialized>)
    if(part STREQUAL "packet_shaded")
      # No fused multiply-adds: the shaded kernel locates samples on cell faces as the one-ray caster
      # (the baseline, without FMA) does, where the interpolant's gradient jumps (ShadedPath).
      target_compile_options(vrquad_${part}_rule_${rule} PRIVATE -ffp-contract=off)
    endif()
    target_sources(vrquad_raycast PRIVATE $<TARGET_OBJECTS:vrquad_${part}_rule_${rule}>)
  endforeach()
endforeach()

if(VRQUAD_BUILD_PYTHON)
  add_subdirectory(python)  # the bindings: they use raycast/ and quadrature/, and nothing uses them
endif()
