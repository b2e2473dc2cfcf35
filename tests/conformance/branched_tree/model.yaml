# A planar tree: a trunk carrying two arms (one with a prismatic forearm) and a fixed sensor mast.
name: branched_tree
planar: true
gravity: [0.5, -9.81]
links:
  - name: trunk
    parent: world
    joint: { name: base, type: revolute, origin: [0.1, 0.0], angle: 0.2 }
    mass: 6.0
    com: [0.0, 0.4]
    inertia: 0.3
  - name: left_arm
    parent: trunk
    joint: { name: left_shoulder, type: revolute, origin: [-0.15, 0.8] }
    mass: 1.2
    shape: { ellipsoid: { length: 0.4, radius: 0.05 }, along: [-1.0, 0.0] }
  - name: left_forearm
    parent: left_arm
    joint: { name: left_slide, type: prismatic, origin: [-0.4, 0.0], axis: [-1.0, 0.2] }
    mass: 0.6
    shape: { cylinder: { length: 0.3, radius: 0.03 }, along: [-1.0, 0.0] }
  - name: right_arm
    parent: trunk
    joint: { name: right_shoulder, type: revolute, origin: [0.15, 0.8], angle: -0.4, actuated: false }
    mass: 1.0
    shape: { box: { size: [0.35, 0.08] }, along: [1.0, 0.0] }
  - name: mast
    parent: trunk
    joint: { name: mast_mount, type: fixed, origin: [0.0, 0.9], angle: 0.1 }
    mass: 0.4
    shape: { rod: { length: 0.3 }, along: [0.0, 1.0] }
contacts:
  - { name: left_hand, link: left_forearm, point: [-0.3, 0.0] }
  - { name: right_hand, link: right_arm, point: [0.35, 0.0] }
  - { name: mast_top, link: mast, point: [0.0, 0.3] }
