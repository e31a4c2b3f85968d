# The replay page's data (writer and reader), and the page in a real browser (headless Chromium
# driven by puppeteer-core from the viewer's npm packages; label "browser").
nullspace_add_test(viewer_replay_data_test
  SOURCES replay_data_test.cpp
  LIBS nullspace_app_support)

nullspace_add_test(viewer_replay_browser_test
  SOURCES replay_browser_test.cpp
  LIBS nullspace_app_support
  LABELS e2e browser
  DEFINES NULLSPACE_NODE_MODULES="${NULLSPACE_VIEWER_NODE_MODULES}"
  COST 60
  CLI)
