name: pendulum
planar: true
gravity: [0.0, -9.81]
links:
  - name: rod
    parent: world
    joint: { name: pivot, type: revolute }
    mass: 1.0
    shape: { rod: { length: 1.0 }, along: [0.0, -1.0] }
contacts:
  - { name: tip, link: rod, point: [0.0, -1.0] }
