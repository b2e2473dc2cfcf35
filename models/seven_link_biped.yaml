# A seven-link planar biped: the paper's five links (Table 1 legs) with two arms hanging from the
# shoulders. The torso is lighter (15 kg) so that the robot weighs what the five-link one does
# (42 kg). Same conventions as five_link_biped.yaml: the stance foot is the base, angles
# counter-clockwise, zero = standing straight with the legs together and the arms hanging down.
# The arms are a pair like the legs: the stance arm is on the stance leg's side, and after a
# step it is the swing arm. Nothing in the walking layer names these joints: `biped walk
# --model seven_link_biped` finds its feet, legs and symmetry from this file.
name: seven_link_biped
planar: true
gravity: [0.0, -9.81]
links:
  - name: stance_shin
    parent: world
    joint: { name: stance_ankle, type: revolute, origin: [0.0, 0.0], actuated: false }
    mass: 4.0
    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [0.0, 1.0] }
  - name: stance_thigh
    parent: stance_shin
    joint: { name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: { lower: 0.0 } }
    mass: 7.0
    shape: { ellipsoid: { length: 0.5, radius: 0.07 }, along: [0.0, 1.0] }
  - name: torso
    parent: stance_thigh
    joint: { name: stance_hip, type: revolute, origin: [0.0, 0.5] }
    mass: 15.0
    shape: { ellipsoid: { length: 0.72, radius: 0.12 }, along: [0.0, 1.0] }
  - name: swing_thigh
    parent: torso
    joint: { name: swing_hip, type: revolute, origin: [0.0, 0.0] }
    mass: 7.0
    shape: { ellipsoid: { length: 0.5, radius: 0.07 }, along: [0.0, -1.0] }
  - name: swing_shin
    parent: swing_thigh
    joint: { name: swing_knee, type: revolute, origin: [0.0, -0.5], limits: { upper: 0.0 } }
    mass: 4.0
    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [0.0, -1.0] }
  - name: stance_arm
    parent: torso
    joint: { name: stance_shoulder, type: revolute, origin: [0.0, 0.6], limits: { lower: -0.8, upper: 0.8 } }
    mass: 2.5
    shape: { ellipsoid: { length: 0.55, radius: 0.04 }, along: [0.0, -1.0] }
  - name: swing_arm
    parent: torso
    joint: { name: swing_shoulder, type: revolute, origin: [0.0, 0.6], limits: { lower: -0.8, upper: 0.8 } }
    mass: 2.5
    shape: { ellipsoid: { length: 0.55, radius: 0.04 }, along: [0.0, -1.0] }
contacts:
  - { name: stance_foot, link: stance_shin, point: [0.0, 0.0] }
  - { name: swing_foot,  link: swing_shin,  point: [0.0, -0.5] }
leg_swap:
  feet: [stance_foot, swing_foot]
  links: [[stance_shin, swing_shin], [stance_thigh, swing_thigh], [stance_arm, swing_arm]]
