# The example rig of docs/rigs.md (docs/examples/flat_rig.py): uvs servos it as it would a
# real camera and robot. Its target images: uvs capture experiments/rigs/flat.yaml
name: rig-flat
rig:
  driver: ../../docs/examples/flat_rig.py:make
  options: {start: [0.8, -0.5, -9.0], start_rotation: [4.0, -3.0, 10.0]}
  bounds: [5, 5, 5, 45, 45, 45]   # the most each axis may move from the start
target:
  image: flat-target.png          # what the camera sees at the target
  landmarks: flat-labels.png      # 0 nothing, k landmark k
servo:
  method: broyden
  perturbation: {translation: 0.1, rotation: 0.5}
  step_limit: {translation: 1.0, rotation: 5.0}
log: {dir: logs}
