# The README's quick start: a 2 x 2 dataset that runs in seconds. A healthy and a cracked
# pinion at two speeds, 0.1 s each, as npz files with their labels in manifest.csv.
#   gear-vib dataset --spec datasets/tiny.yaml --out tiny
base:
  parameters:
    mesh.stiffness_model: potential_energy   # the tooth-resolved stiffness a crack needs
factors:
  fault.crack_depth_mm: [0.0, 1.0]
  operating.speed_rpm: [800, 1200]
duration_s: 0.1
transient_s: 0.05
format: npz
