# RVC3's IBVS-arm scene as closely as uvs can state it: a Puma 560 (Corke's DH table, metres)
# with the camera on its flange, at the nominal pose qn with the wrist turned to look
# straight down at a 0.2 m square 0.5 m below; the arm starts away from the target and must
# bring the square's image back. A fronto-parallel square is where affine appearance is
# ambiguous: projective appearance.
name: puma560
seed: 0
camera:
  resolution: [1024, 1024]
  focal_length: 800
landmarks:
  - vertices: [[-0.1, -0.1], [-0.1, 0.1], [0.1, 0.1], [0.1, -0.1]]
    position: [0.5963, -0.1501, 0.1575]
    rotation: [0, 0, 0]
robot:
  model: puma560
  control: joint
target:
  joints: [0, 45, -180, 0, -45, 0]
start:
  joints: [-8, 38, -172, 10, -52, 15]
features: points
appearance: projective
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
