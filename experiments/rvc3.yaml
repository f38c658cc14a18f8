# Corke's IBVS example, Robotics, Vision and Control 3rd ed., section 15.2.2: four points of a
# 0.5 square at z = 3, the default 1000 x 1000 camera with f = 800 px at (1, 1, -3) turned
# 0.6 rad about its optical axis; the target 1 in front of the square, fronto-parallel (the
# square then spans 400 px). Corke's calibrated IBVS (lambda 0.08): 85 steps.
name: rvc3
seed: 0
camera:
  resolution: [1000, 1000]
  focal_length: 800
  projection: perspective
  field_of_view: unbounded
landmarks:
  - vertices: [[-0.25, -0.25], [-0.25, 0.25], [0.25, 0.25], [0.25, -0.25]]
    position: [0, 0, 3]
    rotation: [0, 0, 0]
robot:
  model: free_flyer
target:
  position: [0, 0, 2]
  rotation: [0, 0, 0]
start:
  position: [1, 1, -3]
  rotation: [0, 0, 34.37746770784939]   # 0.6 rad
features: points
servo:
  method: broyden
  perturbation: {translation: 0.02, rotation: 0.5}
  step_limit: {translation: 0.5, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 1000
bench:
  start_region: {kind: box, half_size: 1, radius: [1, 3], aim: 0.2, roll: 30}
log:
  dir: logs
