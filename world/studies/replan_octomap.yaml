# Replanning with the depth camera (docs/study.md, "Replanning"): hybrid against replan with
# sensing: octomap, on the families with unknown obstacles, 20 problems each.
#   nullspace study world/studies/replan_octomap.yaml -o out/study-replan-octomap --jobs 2
name: octo-replan
seed: 1
robot: {urdf: ../../models/urdf/panda.urdf, tip: panda_link8}
families: {surprise: 20, crossing: 20, blocked: 20, moving-blocker: 20}
strategies: [hybrid, replan]
methods: {kinematic: [exact], dynamic: [virtual-force]}
sensing: octomap
