# Figure 3b (fixation) in time: frames at 30 Hz delivered 2 frames late, a velocity command per frame,
# and a robot that accelerates within limits (translation in units, rotation in degrees).
name: fig3b-continuous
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
  fixation: true
  timing: {mode: continuous, rate: 30, latency: 2, exposure: 0.01}
  latency_compensation: on
robot:
  model: free_flyer
  dynamics:
    max_velocity: [2, 2, 2, 30, 30, 30]
    max_acceleration: [4, 4, 4, 60, 60, 60]
log:
  dir: logs
