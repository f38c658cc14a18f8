# fig3a-texture with its poster over a textured background: a photograph-like backdrop
# (experiments/textures/backdrop.png, python tools/textures.py) on the plane behind the
# landmark, so that the patch's surroundings are texture too, not black.
#
# fig3a with a poster as the landmark: features: texture aligns each landmark's patch of the
# target image on the grey levels (direct alignment, uvs.vision.texture), with no threshold
# and no correspondence. The texture (experiments/textures/poster.png, python
# tools/textures.py) spans the polygon's box in its plane.
name: fig3a-texture-backdrop
seed: 0
camera:
  resolution: [640, 480]
  focal_length: 800
landmarks:
  - vertices: [[-1.2, -1.0], [1.2, -1.0], [1.2, 1.0], [-1.2, 1.0]]   # a rectangle: a poster
    position: [0, 0, 0]
    rotation: [30, 0, 0]
    texture: textures/poster.png
robot:
  model: free_flyer
target: {position: [0, 0, -10], look_at: [0, 0, 0]}
start: {position: [3, -2.5, -13.5], look_at: [0.4, -0.3, 0]}
features: texture
scene:
  background: {level: 110, texture: 0.8, image: textures/backdrop.png}
servo:
  method: broyden
  perturbation: {translation: 0.1, rotation: 0.5}
  step_limit: {translation: 1.0, rotation: 10.0}
  tolerance: 1.0e-3
  max_moves: 3000
log: {dir: logs}
