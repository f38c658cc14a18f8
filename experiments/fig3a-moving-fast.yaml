# Figure 3a with the landmark moving at constant speed (fast): the servo tracks it.
name: fig3a-moving-fast
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  projection: perspective
  field_of_view: unbounded
  pixel_noise: 0.0
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    position: [0, 0, 0]
    rotation: [30, 0, 0]
robot:
  model: free_flyer
target:
  position: [0, 0, -10]
  look_at: [0, 0, 0]
start:
  position: [3, -2.5, -13.5]
  look_at: [0.4, -0.3, 0]
features: points
servo:
  method: broyden
  perturbation: {translation: 0.1, rotation: 0.5}
  step_limit: {translation: 1.0, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 3000
  lost_grace: 2
  target_motion: estimate   # dynamic Broyden: the target's own motion estimated and followed
log:
  dir: logs
target_motion:
  velocity: [0.05, 0.025, 0.0]
  angular_velocity: [0.0, 0.0, 0.5]
