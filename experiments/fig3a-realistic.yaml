# The paper's Figure 3a scene with contours in an image that looks like a camera's: a textured
# background plane behind the landmark, a light at 45 degrees (ambient 0.3), three distractor
# shapes that are not landmarks, and exposure drifting 20% brighter per 100 moves, with sensor
# blur and grey noise. The landmark is tracked by a window around its last region.
name: fig3a-realistic
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  field_of_view: unbounded
  blur: 0.7
  grey_noise: 4
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    position: [0, 0, 0]
    rotation: [30, 0, 0]
    albedo: 0.9
target:
  position: [0, 0, -10]
  look_at: [0, 0, 0]
start:
  position: [3, -2.5, -13.5]
  look_at: [0.4, -0.3, 0]
features: contours
servo:
  method: broyden
  perturbation: {translation: 0.1, rotation: 0.5}
  step_limit: {translation: 1.0, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 3000
  lost_grace: 3
scene:
  background: {level: 100, texture: 0.3, scale: 6}
  light: {direction: [0, -0.7071, -0.7071], ambient: 0.3}
  distractors: 3
  exposure: {drift: 0.2, flicker: 0.01}
log:
  dir: logs
