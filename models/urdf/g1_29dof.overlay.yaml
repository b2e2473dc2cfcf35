# What the URDF cannot say (docs/model-format.md, "Overlay"):
# dynamics-codegen models/urdf/g1_29dof.urdf --overlay models/urdf/g1_29dof.overlay.yaml
floating: true
contacts:
  - { name: left_foot, link: left_ankle_roll_link, point: [0.0, 0.0, 0.0] }
  - { name: right_foot, link: right_ankle_roll_link, point: [0.0, 0.0, 0.0] }
