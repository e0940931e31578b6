frame: base_link
margin: 0.02
obstacles:
  - {name: pipe_low, type: cylinder, radius: 0.07, length: 1.4, xyz: [1.45, -0.35, 0.35], rpy: [1.5708, 0, 0]}
  - {name: pipe_riser, type: cylinder, radius: 0.06, length: 1.8, xyz: [1.2, -0.8, 0.9], rpy: [0, 0, 0]}
  - {name: drum, type: cylinder, radius: 0.3, length: 0.9, xyz: [1.85, -0.45, 0.45], rpy: [0, 0, 0]}
  - {name: boulder, type: sphere, radius: 0.2, xyz: [1.3, 0.15, 0.2]}
