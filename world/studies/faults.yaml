# Faults in the loop (docs/faults.md) on the sphere-modelled Panda: every fault set on the same
# problems, hybrid with the kinematic (exact) and the dynamic (virtual-force) controller. Quote
# each fault: YAML's [a, b] splits at the commas between a fault's keys.
#   nullspace study world/studies/faults.yaml -o out/study-faults --jobs 2
name: panda-faults
seed: 1
robot: {urdf: ../../models/urdf/panda.urdf}
families: {surprise: 10, crossing: 10}
strategies: [hybrid]
methods: {kinematic: [exact], dynamic: [virtual-force]}
faults:
  nominal: []
  dropout-short: ["sensor-dropout:at=0.5,for=0.15"]
  dropout-long: ["sensor-dropout:at=0.5,for=2"]
  sensor-delay: ["sensor-delay:delay=0.05"]
  sensor-noise: ["sensor-noise:sigma=0.002"]
  joint-noise: ["joint-noise:sigma=1e-4,velocity_sigma=1e-3"]
  frozen-encoder: ["frozen-encoder:joint=panda_joint2,at=0.5"]
  weak-drives: ["velocity-limit:factor=0.5", "effort-limit:factor=0.5"]
  latency: ["latency:ticks=5"]
  overrun: ["overrun:every=10,ticks=3"]
  payload: ["payload:mass=1"]
