find_package(GTest REQUIRED)
include(GoogleTest)

add_library(nullspace_test_support INTERFACE)
target_compile_definitions(nullspace_test_support INTERFACE
  NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  NULLSPACE_BINARY="$<TARGET_FILE:nullspace>")
target_include_directories(nullspace_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nullspace_test_support INTERFACE GTest::gtest GTest::gtest_main nullspace_warnings)

# The counting global operator new of allocation_counter.hpp, for the no-allocation tests.
add_library(nullspace_allocation_counter OBJECT allocation_counter.cpp)
target_link_libraries(nullspace_allocation_counter PRIVATE nullspace_warnings)

# nullspace_add_test(NAME SOURCES... LIBS ... [LABELS ...] [DEFINES ...] [COST c] [NOT_SANITIZED] [CLI])
# CLI: the test runs the `nullspace` binary, which is built first. DEFINES: compile definitions.
# The sanitizer tree runs the unit tests only (scripts/test --sanitize excludes the labels "long"
# and "e2e"), so it does not build the others, nor those marked NOT_SANITIZED; without
# NULLSPACE_LONG_TESTS (scripts/test's default suite) the "long" ones are not built either. COST (ctest's property, default 0) makes
# ctest -j start the binary's tests first on a tree that has no timings recorded yet, as in CI.
function(nullspace_add_test name)
  cmake_parse_arguments(ARG "NOT_SANITIZED;CLI" "COST" "SOURCES;LIBS;LABELS;DEFINES" ${ARGN})
  if(NOT ARG_COST)
    set(ARG_COST 0)
  endif()
  if(NULLSPACE_SANITIZE AND (ARG_NOT_SANITIZED OR "long" IN_LIST ARG_LABELS OR "e2e" IN_LIST ARG_LABELS))
    return()
  endif()
  if(NOT NULLSPACE_LONG_TESTS AND "long" IN_LIST ARG_LABELS)  # scripts/test builds them for --long only
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE nullspace_test_support ${ARG_LIBS})
  # The test programs' own code at -O1 (the libraries they test keep the build type's -O3, or
  # the sanitizer tree's -O2): a third less compile time for the Eigen- and gtest-heavy test
  # files, and the same results (no fast-math, no FMA contraction on the x86-64 baseline).
  if(CMAKE_BUILD_TYPE STREQUAL "Release" OR NULLSPACE_SANITIZE)
    target_compile_options(${name} PRIVATE -O1)
  endif()
  if(ARG_DEFINES)
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  endif()
  if(ARG_CLI)
    add_dependencies(${name} nullspace)
  endif()
  # An empty LABELS value would vanish from the property list and make the next word a label.
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES COST ${ARG_COST} LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES COST ${ARG_COST})
  endif()
endfunction()

add_subdirectory(models)
add_subdirectory(reactive)
add_subdirectory(world)
add_subdirectory(planning)
add_subdirectory(episode)
add_subdirectory(apps)
add_subdirectory(viewer)
add_subdirectory(fuzz)
if(NULLSPACE_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# A study on a real one-node Slurm cluster started from Debian's packages (munge, slurm-wlm):
# an array of shards and a dependent merge job give the unsharded study.json. Root only (slurmd).
if(NOT NULLSPACE_SANITIZE)
  add_test(NAME slurm_study
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_study_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:nullspace>)
  set_tests_properties(slurm_study PROPERTIES LABELS "e2e;slurm" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL ON)
endif()

# The installed package works for another CMake project (not under sanitizers: the consumer
# is built without them).
if(NOT NULLSPACE_SANITIZE)
  add_test(NAME install_find_package
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_find_package PROPERTIES LABELS e2e TIMEOUT 300)
endif()

# The source tree stands alone: no file names a folder outside it, every relative link of the
# Markdown docs resolves, the docs cite no issue numbers (tests/docs/check_docs.sh).
add_test(NAME docs_stand_alone
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_docs.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(docs_stand_alone PROPERTIES LABELS e2e TIMEOUT 60)
