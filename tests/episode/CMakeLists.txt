# The local strategy's references: velocities against differences of the poses, the arc's frame.
nullspace_add_test(episode_reference_test
  SOURCES reference_test.cpp
  LIBS nullspace::episode)

# The study's spec, problems, run configurations, Wilson intervals and aggregates.
nullspace_add_test(episode_study_test
  SOURCES study_test.cpp
  LIBS nullspace::episode)

# The replan strategy: hybrid stuck at an unknown wall, replan through; replanned paths re-checked
# densely in Bullet; the replan budget and back-off; determinism; the plan: section's keys.
nullspace_add_test(episode_replan_test
  SOURCES replan_test.cpp
  LIBS nullspace::episode nullspace::world nullspace::planning)

# Faults in the loop: the --fault texts, the layer's identity, each reflex on the shipped scenes.
nullspace_add_test(episode_faults_test
  SOURCES faults_test.cpp
  LIBS nullspace::episode)

# The hybrid strategy's admission of the known static obstacles off the plan.
nullspace_add_test(episode_hybrid_test
  SOURCES hybrid_test.cpp
  LIBS nullspace::episode nullspace::planning)
