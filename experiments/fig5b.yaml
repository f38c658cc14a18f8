# The paper's Figure 5b: two landmark contours on the faces of two blocks about 100 mm across
# (one on top of a 50 mm block, one on a tilted face: not coplanar), the camera starting about
# 250 mm from its target; fixation each step; joint control.
name: fig5b
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  field_of_view: bounded
landmarks:
  - preset: pie270
    size: 60
    position: [505, 70, 50]
  - preset: irregular
    size: 60
    position: [565, 135, 0]
    rotation: [0, 20, 0]
robot:
  model: scorbot_er7
  control: joint
target:
  joints: [10.78, -72.74, 102.95, 39.79, 0]
start:
  joints: [10.8, -122.5, 106.4, 74.6, 15]
features: contours
servo:
  method: broyden
  perturbation: {translation: 2.0, rotation: 0.5}
  step_limit: {translation: 15.0, rotation: 8.0}
  fixation: true
  max_moves: 1000
  lost_grace: 3
