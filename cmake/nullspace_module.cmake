# One place for what every library module (models, reactive, world, planning) does the same way:
# its alias nullspace::<module>, its include root, and its installation as a component of the
# CMake package, with a targets file of its own so that find_package(nullspace COMPONENTS models)
# needs only what models needs.
#
# Headers are included by their place under the project prefix: <nullspace/models/kinematics.hpp>.
# In the build tree, ${NULLSPACE_INCLUDE_ROOT}/nullspace is a link to the source root; installed,
# the headers sit under ${CMAKE_INSTALL_INCLUDEDIR}/nullspace/<module>/.
set(NULLSPACE_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${NULLSPACE_INCLUDE_ROOT})
if(NOT EXISTS ${NULLSPACE_INCLUDE_ROOT}/nullspace)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${NULLSPACE_INCLUDE_ROOT}/nullspace SYMBOLIC)
endif()
set(NULLSPACE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/nullspace)

# nullspace_module(MODULE [PATTERN ... EXCLUDE]...): call in the module's folder after add_library
# (nullspace_MODULE); the optional arguments are install(DIRECTORY) patterns of headers to leave out.
function(nullspace_module module)
  set(target nullspace_${module})
  add_library(nullspace::${module} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${module} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${NULLSPACE_INCLUDE_ROOT}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT nullspace-${module}-targets)
  install(EXPORT nullspace-${module}-targets NAMESPACE nullspace:: DESTINATION ${NULLSPACE_CMAKE_DIR})
  install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/nullspace/${module} FILES_MATCHING PATTERN "*.hpp"
          ${ARGN})
endfunction()
