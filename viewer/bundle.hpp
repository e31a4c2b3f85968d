// The replay viewer's script (viewer/src, bundled with three.js and urdf-loader by esbuild at
// build time), for the pages apps/replay.hpp writes.
#pragma once

#include <string_view>

namespace nullspace::viewer {

/// The minified script; it reads the replay data from the page's
/// <script type="application/json" id="nullspace-replay"> element.
std::string_view replay_bundle();

}  // namespace nullspace::viewer
