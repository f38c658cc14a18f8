# A Franka Emika Panda (7 joints, Franka's modified DH table, metres): the camera on its
# flange looks at one tilted landmark 0.4 m away. Joint control of a redundant arm: the
# step is the minimum-norm one, and a secondary task in the null space of the estimated
# Jacobian keeps the joints away from their limits (servo.joint_limits: avoid). The target has
# joint 3 (which the arm's self-motion turns) at 160 deg, 6 deg from its limit (166), and the
# start at 164.
name: panda
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
landmarks:
  - vertices: [[-0.04, -0.04], [0.048, -0.032], [0.036, 0.044], [-0.028, 0.036], [-0.044, 0.008]]
    position: [-0.768, 0.2688, 0.4797]
    rotation: [-85.17, -31.817, 90.277]
robot:
  model: panda
  control: joint
target:
  joints: [0, 30, 160, -140, 0, 180, 45]
start:
  joints: [6, 24, 164, -146, -6, 172, 52]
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
