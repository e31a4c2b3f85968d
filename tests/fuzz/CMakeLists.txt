# The fuzz targets (docs/reliability.md), one per input a user hands us. Each is one function,
# LLVMFuzzerTestOneInput, built two ways:
# - with NULLSPACE_FUZZ (a Clang tree of its own, scripts/fuzz): a libFuzzer program, fuzz_NAME;
# - in the ordinary and the sanitizer trees: the same function behind replay_main.cpp, run by ctest
#   (fuzz_replay.NAME) over its seeds, their deterministic mutants and the reproducers of every
#   finding (regressions/NAME/), so that a fixed crash stays fixed.
#
# nullspace_fuzz_target(NAME SEEDS path... [MUTANTS n] [SOURCES extra.cpp...])
# SEEDS: files or folders (relative to the project's source folder) libFuzzer starts from and ctest
# replays, each of which must be accepted; regressions/NAME/ is added when it exists (its inputs may
# be refused, never crash).
set(NULLSPACE_FUZZ_TARGETS "" CACHE INTERNAL "")
function(nullspace_fuzz_target name)
  cmake_parse_arguments(ARG "" "MUTANTS" "SEEDS;SOURCES" ${ARGN})
  if(NOT ARG_MUTANTS)
    set(ARG_MUTANTS 0)
  endif()
  set(target fuzz_${name})
  if(NULLSPACE_FUZZ)
    add_executable(${target} ${name}_fuzz.cpp ${ARG_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${name}_fuzz.cpp replay_main.cpp ${ARG_SOURCES})
    if(NOT NULLSPACE_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Release")
      target_compile_options(${target} PRIVATE -O1)
    endif()
  endif()
  target_compile_definitions(${target} PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE nullspace::nullspace fmt::fmt nlohmann_json::nlohmann_json nullspace_warnings)
  set(seeds "")
  foreach(s IN LISTS ARG_SEEDS)
    list(APPEND seeds ${PROJECT_SOURCE_DIR}/${s})
  endforeach()
  set(regressions "")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set(regressions --any ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND seeds ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  # scripts/fuzz reads the seeds of each target from this file.
  string(REPLACE ";" "\n" seed_lines "${seeds}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${target}.seeds "${seed_lines}\n")
  if(NOT NULLSPACE_FUZZ)
    list(FILTER seeds EXCLUDE REGEX "/regressions/")
    add_test(NAME fuzz_replay.${name} COMMAND ${target} --mutants ${ARG_MUTANTS} ${seeds} ${regressions})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz)
  endif()
endfunction()

# The command line's readers the targets call, compiled in (the fuzz tree builds no command line).
set(app_sources ${PROJECT_SOURCE_DIR}/apps/scene_validation.cpp ${PROJECT_SOURCE_DIR}/apps/path_json.cpp)

# The shipped scenes but the one with the real Panda's meshes (a tenth of a second per input, its
# meshes are the mesh target's).
file(GLOB scene_seeds RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/world/scenes/*.yaml)
list(REMOVE_ITEM scene_seeds world/scenes/panda_meshes.yaml)
nullspace_fuzz_target(scene SEEDS ${scene_seeds} MUTANTS 20 SOURCES ${app_sources})
nullspace_fuzz_target(scene_check SEEDS world/scenes/planar4r_wall.yaml world/scenes/surprise.yaml
                      world/scenes/lwr4_shelf.yaml MUTANTS 5 SOURCES ${app_sources})
nullspace_fuzz_target(urdf SEEDS models/urdf robots/real/panda_arm.urdf robots/real/iiwa14.urdf MUTANTS 20)
nullspace_fuzz_target(mesh SEEDS tests/fuzz/corpus/mesh MUTANTS 40)
nullspace_fuzz_target(path_json SEEDS tests/fuzz/corpus/path_json MUTANTS 200 SOURCES ${app_sources})
nullspace_fuzz_target(study_spec SEEDS world/studies MUTANTS 40)
nullspace_fuzz_target(voxel_file SEEDS tests/fuzz/corpus/voxel_file MUTANTS 100)
nullspace_fuzz_target(fault SEEDS tests/fuzz/corpus/fault MUTANTS 20)
