# The smallest valid configuration: every other key takes its documented default.
robot:
  urdf: ../../../config/urdf/two_link_paper_nominal.urdf
