# Two uniform rods hanging from a pin: M has the closed form
# M11 = I1 + I2 + m1 l1²/4 + m2 (l1² + l2²/4 + l1 l2 cos q2), M12 = I2 + m2 (l2²/4 + l1 l2 cos q2 / 2),
# M22 = I2 + m2 l2²/4 with Ii = mi li²/12.
name: double_pendulum
planar: true
gravity: [0.0, -9.81]
links:
  - name: upper
    parent: world
    joint: { name: shoulder, type: revolute }
    mass: 2.0
    shape: { rod: { length: 1.0 }, along: [0.0, -1.0] }
  - name: lower
    parent: upper
    joint: { name: elbow, type: revolute, origin: [0.0, -1.0] }
    mass: 1.5
    shape: { rod: { length: 0.8 }, along: [0.0, -1.0] }
contacts:
  - { name: tip, link: lower, point: [0.0, -0.8] }
