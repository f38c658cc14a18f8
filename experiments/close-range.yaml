# Close range: one landmark that fills about 46% of a bounded 1000 x 1000 image at the target
# (0.58 wide, the target 1 unit in front of it: the RVC3 square's scale), contours, starts
# 3.5-4.5 units behind the target (4.5-5.5 from the landmark) within 15 degrees of the line
# from the landmark through the target. Without the view-keeping step (servo.visibility) the
# approach loses the landmark over the image's border; with it every move predicted to cross the
# border is shortened or bent, and broyden recalibrates as the landmark grows.
name: close-range
seed: 0
camera:
  resolution: [1000, 1000]
  focal_length: 800
  projection: perspective
  field_of_view: bounded
landmarks:
  - vertices: [[-0.25, -0.25], [0.3, -0.2], [0.225, 0.275], [-0.175, 0.225], [-0.275, 0.05]]
    position: [0, 0, 0]
    rotation: [0, 0, 0]
robot:
  model: free_flyer
target:
  position: [0, 0, -1]
  look_at: [0, 0, 0]
start:   # lost at move 15-16 without the view-keeping step (points and contours)
  position: [-0.3761, -0.3528, -5.3326]
  rotation: [-4.5952, 2.4031, -18.8464]
features: contours
appearance: projective   # one fronto-parallel landmark: affine appearance is ambiguous here
servo:
  method: broyden
  perturbation: {translation: 0.02, rotation: 0.5}
  step_limit: {translation: 0.5, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 1000
  visibility: {margin: 10}
bench:
  start_region: {kind: approach, radius: [3.5, 4.5], cone: 15, aim: 0.1, roll: 20}
log:
  dir: logs
