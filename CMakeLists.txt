cmake_minimum_required(VERSION 3.22)
project(nullspace VERSION 0.1.0 LANGUAGES CXX)

option(NULLSPACE_TESTS "Build the tests" ON)
option(NULLSPACE_BENCHMARKS "Build the benchmarks in tests/benchmarks" ON)
option(NULLSPACE_LONG_TESTS "Build the long test suites (ctest label long)" ON)
option(NULLSPACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The libFuzzer targets of tests/fuzz (docs/reliability.md): Clang only; implies the sanitizers and
# instruments every library for coverage; builds nothing but the libraries and those targets.
option(NULLSPACE_FUZZ "Build the libFuzzer targets in tests/fuzz (Clang; ASan+UBSan)" OFF)
# ThreadSanitizer (scripts/test --tsan): the command line only, for `compare --jobs` and `study --jobs`.
option(NULLSPACE_TSAN "Build with ThreadSanitizer" OFF)
if(NULLSPACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NULLSPACE_FUZZ needs Clang's libFuzzer (configure with -DCMAKE_CXX_COMPILER=clang++; "
                        "scripts/fuzz does)")
  endif()
  set(NULLSPACE_SANITIZE ON)
  set(NULLSPACE_TESTS OFF)
  set(NULLSPACE_BENCHMARKS OFF)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/nullspace_module.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
pkg_check_modules(CONSOLE_BRIDGE REQUIRED IMPORTED_TARGET console_bridge)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)

# Warnings for our own targets only.
add_library(nullspace_warnings INTERFACE)
target_compile_options(nullspace_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                                    -Wno-deprecated-copy)
add_library(nullspace_options INTERFACE)
target_compile_features(nullspace_options INTERFACE cxx_std_20)
if(NULLSPACE_SANITIZE)
  # UBSan reports stay recoverable so that scripts/sanitizers/ubsan.supp can apply; the
  # UBSAN_OPTIONS of scripts/test (halt_on_error=1) make every unsuppressed report fatal.
  #
  # All of UBSan but its alignment check. That check instruments every load and store of every
  # inlined Eigen expression and costs an Eigen-heavy file about 40 % of its compile time
  # (planning/ik.cpp: 96 s with it, 58 s without). On x86-64 a misaligned scalar access is defined by the
  # hardware, and a misaligned fixed-size Eigen object, the case that matters, makes Eigen's
  # aligned SSE2 loads (movapd) fault at once, in either build.
  target_compile_options(nullspace_options INTERFACE -fsanitize=address,undefined -fno-sanitize=alignment
                                                     -fno-omit-frame-pointer)
  if(NULLSPACE_FUZZ)  # coverage feedback for libFuzzer from every library
    target_compile_options(nullspace_options INTERFACE -fsanitize=fuzzer-no-link)
  endif()
  target_link_options(nullspace_options INTERFACE -fsanitize=address,undefined -fno-sanitize=alignment)
  # Under AddressSanitizer Eigen stops trusting glibc's 16-byte malloc alignment and switches to
  # its own offset allocator. Our binaries would then free (or allocate) Eigen buffers differently
  # from the uninstrumented libraries that share those inline functions with them (OMPL's
  # ProjectionMatrix::ComputeRandom frees a JacobiSVD buffer that our instantiation allocated:
  # "attempting free on address which was not malloc()-ed"). Keep the ordinary scheme.
  target_compile_definitions(nullspace_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(NULLSPACE_TSAN)
  target_compile_options(nullspace_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(nullspace_options INTERFACE -fsanitize=thread)
endif()
set_target_properties(nullspace_options PROPERTIES EXPORT_NAME options)
install(TARGETS nullspace_options EXPORT nullspace-models-targets)

# Module libraries; each directory defines nullspace_<module> and the alias nullspace::<module>.
add_subdirectory(models)
add_subdirectory(reactive)
add_subdirectory(world)
add_subdirectory(planning)
add_subdirectory(episode)

# nullspace::nullspace: every module.
add_library(nullspace_all INTERFACE)
target_link_libraries(nullspace_all INTERFACE nullspace::models nullspace::reactive nullspace::world
                                              nullspace::planning nullspace::episode)
set_target_properties(nullspace_all PROPERTIES EXPORT_NAME nullspace)
add_library(nullspace::nullspace ALIAS nullspace_all)
install(TARGETS nullspace_all EXPORT nullspace-all-targets)
install(EXPORT nullspace-all-targets NAMESPACE nullspace:: DESTINATION ${NULLSPACE_CMAKE_DIR})

if(NULLSPACE_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(viewer)
add_subdirectory(apps)

if(NULLSPACE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installed package: find_package(nullspace [COMPONENTS models reactive world planning episode]), then link
# nullspace::<component>, or nullspace::nullspace for all of them (cmake/nullspaceConfig.cmake.in).
configure_package_config_file(cmake/nullspaceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/nullspaceConfig.cmake
                              INSTALL_DESTINATION ${NULLSPACE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/nullspaceConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/nullspaceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/nullspaceConfigVersion.cmake
        DESTINATION ${NULLSPACE_CMAKE_DIR})
install(DIRECTORY models/urdf DESTINATION ${CMAKE_INSTALL_DATADIR}/nullspace)
