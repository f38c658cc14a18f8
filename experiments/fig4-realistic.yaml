# The paper's Figure 4 in an image that looks like a camera's (textured table, light at 45
# degrees from above, three distractors, exposure drift; see fig3a-realistic.yaml): the
# Scorbot ER-VII, camera in the hand, one landmark contour about 126 mm long, the camera
# starting about 450 mm from its target (direct path), fixation at every step, joint control.
# Lengths in mm.
name: fig4-realistic
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  field_of_view: bounded
  blur: 0.7
  grey_noise: 4
landmarks:
  - preset: irregular
    size: 126
    position: [603.9, 0, 0]
robot:
  model: scorbot_er7
  control: joint
  camera_mount: {position: [0, 0, 60], rotation: [0, 0, 90]}
target:
  joints: [0, -72.12, 101.29, 35.83, 0]
start:
  joints: [3, -116, 53, 119.1, 25]
features: contours
servo:
  method: broyden
  perturbation: {translation: 2.0, rotation: 0.5}
  step_limit: {translation: 30.0, rotation: 8.0}
  fixation: true
  max_moves: 1000
  lost_grace: 3
scene:
  background: {level: 100, texture: 0.3, scale: 6}
  light: {direction: [0, -0.7071, 0.7071], ambient: 0.3}  # from above the table
  distractors: 3
  exposure: {drift: 0.2, flicker: 0.01}
