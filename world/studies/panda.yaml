# The default study (docs/study.md): the Panda of models/urdf, 300 generated problems, global
# against local against hybrid, every kinematic and dynamic avoidance method.
#   nullspace study world/studies/panda.yaml -o out/study-panda --jobs 2
name: panda-default
seed: 1
robot: {urdf: ../../models/urdf/panda.urdf, tip: panda_link8}
families: {surprise: 100, crossing: 100, trap: 50, shelf: 50}
strategies: [global, local, hybrid]
methods: {kinematic: [exact, redefined, approximate], dynamic: [virtual-force, impedance]}
sensing: exact
