# A Franka Emika Panda (7 joints, Franka's modified DH table, metres): the camera on its
# flange looks down at one tilted landmark 0.4 m below. Joint control of a redundant arm: the
# step is the minimum-norm one, and a secondary task in the null space of the estimated
# Jacobian keeps the joints away from their limits (servo.joint_limits: avoid). The start has
# joint 7 (the roll about the camera's axis) at 150 deg, near its limit of 166.
name: panda
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
landmarks:
  - vertices: [[-0.04, -0.04], [0.048, -0.032], [0.036, 0.044], [-0.028, 0.036], [-0.044, 0.008]]
    position: [0.4499, 0.0, 0.1657]
    rotation: [30, 0, 0]
robot:
  model: panda
  control: joint
target:
  joints: [0, -20, 0, -120, 0, 100, 45]
start:
  joints: [6, -28, 8, -128, -6, 108, 150]
features: points
servo:
  method: broyden
  perturbation: {translation: 0.005, rotation: 0.5}
  step_limit: {translation: 0.05, rotation: 5.0}
  tolerance: 1.0e-3
  max_moves: 3000
  lost_grace: 2
bench:
  start_region: {kind: joints, joint_half_width: 10}
log:
  dir: logs
