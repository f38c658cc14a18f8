# ViSP's photometric visual servoing example (example/direct-visual-servoing/
# photometricVisualServoing.cpp) as closely as uvs can state it: a picture on a 0.6 x 0.43 m
# plane, a 320 x 240 camera with f = 870 px and the principal point at the centre, the target
# view 1 m in front of the plane (ViSP's cdMo), the start at ViSP's cMo = (0, 0, 1.2 m,
# theta-u (15, -5, 20) deg) turned into uvs's camera pose in the plane's frame. ViSP textures
# the plane with a photograph of a Klimt painting and servoes on every pixel of the image, the
# picture filling it; uvs's landmark is the picture's central 0.3 x 0.215 m (261 x 187 px at the
# target), since a patch it aligns must stay whole inside the image, textured with its own
# poster (experiments/textures/poster.png, python tools/textures.py). The servo is uvs's,
# blind: direct alignment of the patch gives omega (features: texture), no intrinsics, no
# depth. python benchmarks/photometric.py runs every method from ViSP's start.
name: photometric
seed: 0
camera:
  resolution: [320, 240]
  focal_length: 870
  field_of_view: bounded
landmarks:
  - vertices: [[-0.15, -0.1075], [0.15, -0.1075], [0.15, 0.1075], [-0.15, 0.1075]]
    position: [0, 0, 0]
    texture: textures/poster.png
robot:
  model: free_flyer
target: {position: [0, 0, -1], rotation: [0, 0, 0]}
start: {position: [-0.15523, -0.285917, -1.155056], rotation: [-15.57119, 2.262132, -20.436442]}
features: texture
appearance: projective
servo:
  method: broyden
  perturbation: {translation: 0.01, rotation: 0.5}
  step_limit: {translation: 0.1, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 1000
log: {dir: logs}
