# ViSP's four-point IBVS tutorial (tutorial-ibvs-4pts): a 0.2 square at z = 0; the camera
# starts at cMo = (0.15, -0.1, 1) with theta-u (10, -10, 50) deg (written here as the camera
# pose in the world, cMo inverted) and ends 0.75 in front of the square, fronto-parallel.
# ViSP's calibrated IBVS: 191 iterations at lambda 0.5, 91 with its adaptive gain.
name: visp-4pts
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  projection: perspective
  field_of_view: unbounded
landmarks:
  - vertices: [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    position: [0, 0, 0]
    rotation: [0, 0, 0]
robot:
  model: free_flyer
target:
  position: [0, 0, -0.75]
  rotation: [0, 0, 0]
start:
  position: [-0.242845, 0.098355, -0.98176]
  rotation: [-12.907274, 4.617152, -50.768289]
features: points
servo:
  method: broyden
  perturbation: {translation: 0.005, rotation: 0.5}
  step_limit: {translation: 0.1, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 1000
bench:
  start_region: {kind: box, half_size: 0.25, radius: [0.2, 0.6], aim: 0.2, roll: 30}
log:
  dir: logs
