# The paper's Figure 5a: the Scorbot ER-VII servoing on one landmark contour about 100 mm
# long, the camera starting about 500 mm from its target; fixation each step; Cartesian control.
name: fig5a-cartesian
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  field_of_view: bounded
landmarks:
  - preset: l_shape
    size: 100
    position: [568, -142, 0]
    rotation: [0, 0, 20]
robot:
  model: scorbot_er7
  control: cartesian
target:
  joints: [-14.04, -76.52, 118.32, 18.2, 0]
start:
  joints: [-12, -118.4, 50.1, 123.8, -20]
features: contours
servo:
  method: broyden
  perturbation: {translation: 2.0, rotation: 0.5}
  step_limit: {translation: 15.0, rotation: 3.0}
  fixation: true
  max_moves: 1000
  lost_grace: 3
