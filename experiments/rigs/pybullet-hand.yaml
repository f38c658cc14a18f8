# A KUKA LBR iiwa in PyBullet (uvs.rigs.pybullet_arm: its own URDF, its joint control and
# physics, its CPU renderer), camera on the wrist over a board of two landmarks; uvs servos
# six of its joints, told nothing of the arm, the camera or the board. Needs the sim extra
# (make install has it). The target images: uvs capture experiments/rigs/pybullet-hand.yaml
name: pybullet-hand
rig:
  driver: uvs.rigs.pybullet_arm:make
  options:
    mount: hand
    start: [3, 43, 0, -77, 2, 64, -5]    # degrees, all seven joints
    target: [0, 40, 0, -80, 0, 60, 0]
  bounds: [30, 30, 30, 30, 30, 30]       # the most each joint may move from the start, deg
target:
  image: pybullet-hand-target.png
  landmarks: pybullet-hand-labels.png
servo:
  method: broyden
  perturbation: {translation: 0.01, rotation: 2.0}
  step_limit: {translation: 0.05, rotation: 4.0}
  max_moves: 500
log: {dir: logs}
