# The KUKA LWR 4 (models/urdf/lwr4.urdf) over every family, 20 problems each.
#   nullspace study world/studies/lwr.yaml -o out/study-lwr --jobs 2
name: lwr-default
seed: 1
robot: {urdf: ../../models/urdf/lwr4.urdf}
families: {surprise: 20, crossing: 20, trap: 20, shelf: 20, window: 20, clutter: 20}
strategies: [global, local, hybrid]
methods: {kinematic: [exact, redefined, approximate], dynamic: [virtual-force, impedance]}
