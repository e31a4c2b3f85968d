# The planar 4R arm (models/urdf/planar4r.urdf) in its x–z plane, every family, 20 problems
# each: small and fast, for trying a controller change.
#   nullspace study world/studies/planar4r.yaml -o out/study-planar4r --jobs 2
name: planar4r-default
seed: 1
robot: {urdf: ../../models/urdf/planar4r.urdf}
families: {surprise: 20, crossing: 20, trap: 20, shelf: 20, window: 20, clutter: 20}
strategies: [global, local, hybrid]
methods: {kinematic: [exact, redefined, approximate], dynamic: [virtual-force, impedance]}
