robot:
  urdf: ../../../config/urdf/two_link_paper_nominal.urdf
controller:
  kp: 100
  kd: 20
