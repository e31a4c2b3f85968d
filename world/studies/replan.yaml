# Replanning against hybrid on every family (docs/study.md, "Replanning"): the Panda of
# models/urdf, 30 problems of each of the eight families, global, local, hybrid and replan with the
# kinematic exact method and the dynamic virtual forces.
#   nullspace study world/studies/replan.yaml -o out/study-replan --jobs 2
name: panda-replan
seed: 1
robot: {urdf: ../../models/urdf/panda.urdf, tip: panda_link8}
families: {surprise: 30, crossing: 30, trap: 30, shelf: 30, window: 30, clutter: 30, blocked: 30, moving-blocker: 30}
strategies: [global, local, hybrid, replan]
methods: {kinematic: [exact], dynamic: [virtual-force]}
sensing: exact
