# The paper's Figure 6a: the movement field of the full estimated Jacobian around the Figure 3
# target, one tilted landmark; its weak-perspective ambiguous viewpoint lies inside the grid
# (uvs quiver experiments/fig6a.yaml).
name: fig6a
seed: 0
camera: {resolution: [640, 480], focal_length: 800}
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    position: [0, 0, 0]
    rotation: [-25, 25, 0]
target: {position: [0, 0, -10], look_at: [0, 0, 0]}
start: {position: [3, -2.5, -13.5], look_at: [0.4, -0.3, 0]}
servo:
  method: calibration
  perturbation: {translation: 0.1, rotation: 0.5}
