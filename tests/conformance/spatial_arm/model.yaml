# A spatial arm: yaw, pitch and a skew-axis joint, rpy origins, full inertia tensors, a slide.
name: spatial_arm
gravity: [0.0, 0.0, -9.81]
links:
  - name: base_link
    parent: world
    joint: { name: yaw, type: revolute, axis: [0.0, 0.0, 1.0], origin: { xyz: [0.0, 0.0, 0.1] } }
    mass: 3.0
    com: [0.0, 0.0, 0.15]
    inertia: [0.03, 0.03, 0.02, 0.0, 0.0, 0.0]
  - name: upper
    parent: base_link
    joint: { name: pitch, type: revolute, axis: [0.0, 1.0, 0.0], origin: { xyz: [0.0, 0.05, 0.3], rpy: [0.1, 0.0, 0.2] } }
    mass: 2.0
    com: [0.2, 0.01, 0.0]
    inertia: [0.004, 0.03, 0.031, 0.001, -0.0005, 0.0002]
  - name: fore
    parent: upper
    joint: { name: twist, type: revolute, axis: [0.3, -0.5, 0.8], origin: { xyz: [0.4, 0.0, 0.0], rpy: [0.0, 0.3, -0.1] } }
    mass: 1.0
    shape: { cylinder: { length: 0.35, radius: 0.04 }, along: [1.0, 0.0, 0.2] }
  - name: tool
    parent: fore
    joint: { name: extend, type: prismatic, axis: [1.0, 0.0, 0.0], origin: { xyz: [0.35, 0.0, 0.07] } }
    mass: 0.5
    shape: { ellipsoid: { length: 0.2, radius: 0.03 }, along: [1.0, 0.0, 0.0] }
contacts:
  - { name: tool_tip, link: tool, point: [0.2, 0.0, 0.0] }
  - { name: elbow, link: fore, point: [0.0, 0.05, 0.0] }
