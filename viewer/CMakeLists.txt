# The replay viewer (docs/replay.md): viewer/src bundled with three.js and urdf-loader (npm,
# pinned by package-lock.json) into one script by esbuild, then compiled into the command line
# as a string (viewer/bundle.hpp). npm installs into the build tree, never into the sources.
find_program(NULLSPACE_NODE node)
find_program(NULLSPACE_NPM npm)
if(NOT NULLSPACE_NODE OR NOT NULLSPACE_NPM)
  message(FATAL_ERROR "The replay viewer needs Node.js and npm (Debian: apt-get install nodejs npm; "
                      "scripts/test and scripts/demo install them)")
endif()

set(_viewer_bin ${CMAKE_CURRENT_BINARY_DIR})
set(_viewer_src ${CMAKE_CURRENT_SOURCE_DIR})
set(NULLSPACE_VIEWER_NODE_MODULES ${_viewer_bin}/node_modules CACHE INTERNAL "")
file(GLOB _viewer_sources CONFIGURE_DEPENDS ${_viewer_src}/src/*.js)

add_custom_command(
  OUTPUT ${_viewer_bin}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${_viewer_src}/package.json ${_viewer_src}/package-lock.json ${_viewer_bin}
  COMMAND ${NULLSPACE_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_viewer_bin}/npm-ci.stamp
  WORKING_DIRECTORY ${_viewer_bin}
  DEPENDS ${_viewer_src}/package.json ${_viewer_src}/package-lock.json
  COMMENT "viewer: npm ci (three, urdf-loader, esbuild, puppeteer-core)"
  VERBATIM)

add_custom_command(
  OUTPUT ${_viewer_bin}/replay.js
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${_viewer_bin}/node_modules
          ${_viewer_bin}/node_modules/.bin/esbuild ${_viewer_src}/src/main.js --bundle --minify --format=iife
          --target=es2020 --charset=ascii --legal-comments=none --log-level=warning
          --outfile=${_viewer_bin}/replay.js
  DEPENDS ${_viewer_bin}/npm-ci.stamp ${_viewer_sources}
  COMMENT "viewer: esbuild bundle"
  VERBATIM)

add_custom_command(
  OUTPUT ${_viewer_bin}/bundle.cpp
  COMMAND ${NULLSPACE_NODE} ${_viewer_src}/embed.mjs ${_viewer_bin}/replay.js ${_viewer_bin}/bundle.cpp
  DEPENDS ${_viewer_bin}/replay.js ${_viewer_src}/embed.mjs
  COMMENT "viewer: bundle as C++"
  VERBATIM)

add_library(nullspace_viewer_bundle STATIC ${_viewer_bin}/bundle.cpp)
target_include_directories(nullspace_viewer_bundle PUBLIC ${PROJECT_SOURCE_DIR})  # "viewer/bundle.hpp"
