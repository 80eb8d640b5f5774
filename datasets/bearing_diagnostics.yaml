# The bearing and shaft classes of docs/DIAGNOSTICS.md (make bearing-diagnostics): a
# healthy gearbox; outer-race, inner-race and ball defects of the pinion's 6205 at CWRU's
# three widths; an unbalanced pinion; a pinion shaft misaligned to its drive; at three speeds, six seeds each, seen by the
# accelerometer on the pinion's bearing (with its noise) and the keyphasor.
#   gear-vib dataset --spec datasets/bearing_diagnostics.yaml --out out/bearing_diagnostics
# A class more is one line under cases (its fault's keys); the study labels the members by
# their fault kind (the manifest's fault column), so a new kind is a class of its own.
base:
  parameters:
    supports.bearing_model: ball
    sensor.locations: [pinion_bearing.y]
    operating.torque_noise_nm: 0.5   # the crack study's random load (1 % of 50 N*m)
cases:
  healthy: {}
  outer_0.178: {fault.bearing_location: outer, fault.bearing_defect_mm: 0.178}
  outer_0.356: {fault.bearing_location: outer, fault.bearing_defect_mm: 0.356}
  outer_0.533: {fault.bearing_location: outer, fault.bearing_defect_mm: 0.533}
  inner_0.178: {fault.bearing_location: inner, fault.bearing_defect_mm: 0.178}
  inner_0.356: {fault.bearing_location: inner, fault.bearing_defect_mm: 0.356}
  inner_0.533: {fault.bearing_location: inner, fault.bearing_defect_mm: 0.533}
  ball_0.178: {fault.bearing_location: ball, fault.bearing_defect_mm: 0.178}
  ball_0.356: {fault.bearing_location: ball, fault.bearing_defect_mm: 0.356}
  ball_0.533: {fault.bearing_location: ball, fault.bearing_defect_mm: 0.533}
  # U = 300 g mm on the 0.78 kg pinion: ISO 21940-11 grade G = U w / (1000 m) = 40 mm/s at
  # 1000 rpm, 60 at 1500 and 72 at 1800: a rotor far outside its balance grade (G 6.3
  # allows 47 g mm at 1000 rpm); a force of 3.3 N at 1000 rpm, 10.7 N at 1800
  unbalance: {fault.pinion_unbalance_g_mm: 300.0}
  # 100 um parallel offset through the default coupling: a 2x force of 100 N
  misalignment: {fault.misalignment_um: 100.0}
factors:
  operating.speed_rpm: [1000, 1500, 1800]
replicates: {count: 6, first_seed: 0}   # the study trains on seeds 0-2, tests on 3-5
duration_s: 2.0
transient_s: 0.3
topics: [sensor, tacho_pulses]
format: mcap
