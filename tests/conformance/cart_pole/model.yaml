# A cart on a rail (prismatic) carrying a pole (revolute), with an actuated cart and a passive pole.
name: cart_pole
planar: true
gravity: [0.0, -9.81]
links:
  - name: cart
    parent: world
    joint: { name: slide, type: prismatic, axis: [1.0, 0.0] }
    mass: 1.0
    shape: { box: { size: [0.3, 0.1] }, along: [0.0, 1.0] }
  - name: pole
    parent: cart
    joint: { name: hinge, type: revolute, origin: [0.0, 0.05], actuated: false }
    mass: 0.3
    shape: { rod: { length: 0.8 }, along: [0.0, 1.0] }
contacts:
  - { name: pole_tip, link: pole, point: [0.0, 0.8] }
