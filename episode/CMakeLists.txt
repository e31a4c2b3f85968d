# episode/: one episode as a library call (scene + settings → plan → simulation with the
# controller in the loop → record and metrics), above planning/, reactive/ and world/. The
# command line's run, compare and study call it.
add_library(nullspace_episode
  episode.cpp
  extra_tasks.cpp
  faults.cpp
  goal_states.cpp
  reference.cpp
  replanner.cpp
  run_record.cpp
  run_settings.cpp
  study.cpp
)
nullspace_module(episode)
target_link_libraries(nullspace_episode
  PUBLIC nullspace::models nullspace::reactive nullspace::world nullspace::planning nullspace_options
         nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings> fmt::fmt)
