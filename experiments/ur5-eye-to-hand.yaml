# Eye-to-hand: a camera fixed in the world watches a landmark carried by a UR5's flange
# (frame: end) and the arm brings the landmark's view to the target's. The servo is as blind
# as ever: it sees omega and sends joint commands.
name: ur5-eye-to-hand
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
  pose: {position: [-1.0745, -0.1091, 0.4195], look_at: [-0.4745, -0.1091, 0.4195], up: [0, 0, 1]}
landmarks:
  - vertices: [[-0.04, -0.04], [0.048, -0.032], [0.036, 0.044], [-0.028, 0.036], [-0.044, 0.008]]
    frame: end
    position: [0, 0, 0.01]
    rotation: [30, 0, 0]
robot:
  model: ur5
  control: joint
  camera: fixed
target:
  joints: [0, -90, 90, 0, 90, 0]
start:
  joints: [8, -98, 100, -8, 82, 10]
features: points
servo:
  method: broyden
  perturbation: {translation: 0.005, rotation: 0.5}
  step_limit: {translation: 0.05, rotation: 5.0}
  tolerance: 1.0e-3
  max_moves: 3000
  lost_grace: 2
bench:
  start_region: {kind: joints, joint_half_width: 12}
log:
  dir: logs
