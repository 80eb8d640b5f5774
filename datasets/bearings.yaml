# Bearing classes, as CWRU's: a healthy pinion bearing (6205) and outer-race, inner-race
# and ball defects of CWRU's three widths (0.178, 0.356, 0.533 mm), at three speeds, seen
# by the accelerometer on the pinion's bearing (the drive end). Members with no location
# are healthy whatever their width says (label "healthy").
#   gear-vib dataset --spec datasets/bearings.yaml --out bearings
#   gear-vib indicators bearings --out bearings.csv   # the envelope lines per member
base:
  parameters:
    supports.bearing_model: ball
    sensor.locations: [pinion_bearing.y]
factors:
  fault.bearing_location: [none, outer, inner, ball]
  fault.bearing_defect_mm: [0.178, 0.356, 0.533]
  operating.speed_rpm: [1000, 1500, 1800]
duration_s: 1.0
transient_s: 0.3
format: npz
