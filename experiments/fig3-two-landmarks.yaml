# Figure 3 scene with a second, non-coplanar landmark (the paper's remedy for the pose
# ambiguity); broyden, no fixation.
name: fig3-two-landmarks
seed: 0
camera: {resolution: [640, 480], focal_length: 800}
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    position: [0, 0, 0]
    rotation: [30, 0, 0]
  - vertices: [[-0.8, -0.6], [0.9, -0.9], [0.7, 0.8], [-0.2, 1.0], [-0.9, 0.3]]
    position: [2.5, -1.5, 1.0]
    rotation: [-20, 35, 10]
target: {position: [0, 0, -10], look_at: [0.8, -0.5, 0.3]}
start: {position: [3, -2.5, -13.5], look_at: [1.2, -0.8, 0]}
servo:
  method: broyden
  step_limit: {translation: 1.0, rotation: 10.0}
  max_moves: 3000
