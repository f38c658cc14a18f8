# The paper's Figure 6b: as fig6a with a second, non-coplanar landmark whose weak-perspective
# ambiguity lies in the opposite quadrant; it removes the first one's ambiguity.
name: fig6b
seed: 0
camera: {resolution: [640, 480], focal_length: 800}
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    position: [0, 0, 0]
    rotation: [-25, 25, 0]
  - vertices: [[-0.8, -0.6], [0.9, -0.9], [0.7, 0.8], [-0.2, 1.0], [-0.9, 0.3]]
    position: [1.5, 1.2, 0.8]
    rotation: [25, -25, 0]
target: {position: [0, 0, -10], look_at: [0.6, 0.5, 0.3]}
start: {position: [3, -2.5, -13.5], look_at: [0.4, -0.3, 0]}
servo:
  method: calibration
  perturbation: {translation: 0.1, rotation: 0.5}
