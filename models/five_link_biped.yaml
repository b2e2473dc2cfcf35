# The five-link planar biped of the paper (Table 1): uniform solid ellipsoids, point feet.
# Single support: the stance foot is the base (a pinned, passive "ankle"), so the robot is one
# open chain: stance shin → stance thigh → torso → swing thigh → swing shin.
# Coordinates (all angles counter-clockwise, zero = standing straight, legs together):
#   q1 stance shin absolute angle from vertical, q2 stance knee, q3 stance hip (torso relative to
#   stance thigh), q4 swing hip (swing thigh relative to torso), q5 swing knee.
name: five_link_biped
planar: true                 # motion in the x–y plane; every joint turns about z
gravity: [0.0, -9.81]
base: stance_shin            # the root link (re-root with base: { link: swing_shin, at: swing_foot })
links:
  - name: stance_shin
    parent: world
    joint: { name: stance_ankle, type: revolute, origin: [0.0, 0.0], actuated: false }
    mass: 4.0
    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [0.0, 1.0] }
  - name: stance_thigh
    parent: stance_shin
    joint: { name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: { lower: 0.0 } }   # a human knee bends one way
    mass: 7.0
    shape: { ellipsoid: { length: 0.5, radius: 0.07 }, along: [0.0, 1.0] }
  - name: torso
    parent: stance_thigh
    joint: { name: stance_hip, type: revolute, origin: [0.0, 0.5] }
    mass: 20.0
    shape: { ellipsoid: { length: 0.72, radius: 0.12 }, along: [0.0, 1.0] }
  - name: swing_thigh
    parent: torso            # so that u(swing_hip) is the torso-on-thigh motor torque
    joint: { name: swing_hip, type: revolute, origin: [0.0, 0.0] }
    mass: 7.0
    shape: { ellipsoid: { length: 0.5, radius: 0.07 }, along: [0.0, -1.0] }
  - name: swing_shin
    parent: swing_thigh
    joint: { name: swing_knee, type: revolute, origin: [0.0, -0.5], limits: { upper: 0.0 } }
    mass: 4.0
    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [0.0, -1.0] }
contacts:
  - { name: stance_foot, link: stance_shin, point: [0.0, 0.0] }
  - { name: swing_foot,  link: swing_shin,  point: [0.0, -0.5] }
# The walking layer's relabelling when the legs exchange roles (DESIGN §2): the swing foot becomes
# the stance foot, each paired link takes its partner's label (the torso keeps its own).
leg_swap:
  feet: [stance_foot, swing_foot]
  links: [[stance_shin, swing_shin], [stance_thigh, swing_thigh]]
