# A UR5 (Universal Robots' DH table, metres) with a camera on its flange looking down at one
# tilted landmark 0.4 m below; joint control, point features. The bench draws starts in joint
# space: each joint within +-12 deg of the target's.
name: ur5
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
landmarks:
  - vertices: [[-0.04, -0.04], [0.048, -0.032], [0.036, 0.044], [-0.028, 0.036], [-0.044, 0.008]]
    position: [-0.4869, -0.1091, 0.0319]
    rotation: [30, 0, 0]
robot:
  model: ur5
  control: joint
target:
  joints: [0, -90, 90, -90, -90, 0]
start:
  joints: [8, -98, 100, -82, -84, 10]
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
