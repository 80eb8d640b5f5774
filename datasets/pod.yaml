# The probability-of-detection dataset of docs/DIAGNOSTICS.md (make pod): healthy pinions
# and a root crack on pinion tooth 0 at six depths from 0.25 to 3 mm (log-spaced, about
# x1.64 a step), for each of the three crack models (fault.crack_model; the parabolic
# profile of the default), at two speeds, two loads and many seeds, seen by the
# accelerometer on the pinion's bearing (with its noise) and the keyphasor.
#   gear-vib dataset --spec datasets/pod.yaml --out out/pod
# A healthy gear has no crack model, so the healthy members are one case, shared by the
# three models (a factor over fault.crack_model would simulate the same healthy gear three
# times); the cracked ones are one case per model and depth.
base:
  parameters:
    mesh.stiffness_model: potential_energy
    sensor.locations: [pinion_bearing.y]
    operating.torque_noise_nm: 0.5   # the crack study's random load (1 % of 50 N*m)
cases:
  healthy: {}
  fillet_0.25: {fault.crack_model: fillet, fault.crack_depth_mm: 0.25}
  fillet_0.4: {fault.crack_model: fillet, fault.crack_depth_mm: 0.4}
  fillet_0.65: {fault.crack_model: fillet, fault.crack_depth_mm: 0.65}
  fillet_1.1: {fault.crack_model: fillet, fault.crack_depth_mm: 1.1}
  fillet_1.8: {fault.crack_model: fillet, fault.crack_depth_mm: 1.8}
  fillet_3: {fault.crack_model: fillet, fault.crack_depth_mm: 3.0}
  tian_0.25: {fault.crack_model: tian, fault.crack_depth_mm: 0.25}
  tian_0.4: {fault.crack_model: tian, fault.crack_depth_mm: 0.4}
  tian_0.65: {fault.crack_model: tian, fault.crack_depth_mm: 0.65}
  tian_1.1: {fault.crack_model: tian, fault.crack_depth_mm: 1.1}
  tian_1.8: {fault.crack_model: tian, fault.crack_depth_mm: 1.8}
  tian_3: {fault.crack_model: tian, fault.crack_depth_mm: 3.0}
  chen_shao_0.25: {fault.crack_model: chen_shao, fault.crack_depth_mm: 0.25}
  chen_shao_0.4: {fault.crack_model: chen_shao, fault.crack_depth_mm: 0.4}
  chen_shao_0.65: {fault.crack_model: chen_shao, fault.crack_depth_mm: 0.65}
  chen_shao_1.1: {fault.crack_model: chen_shao, fault.crack_depth_mm: 1.1}
  chen_shao_1.8: {fault.crack_model: chen_shao, fault.crack_depth_mm: 1.8}
  chen_shao_3: {fault.crack_model: chen_shao, fault.crack_depth_mm: 3.0}
factors:
  operating.speed_rpm: [1200, 1800]
  operating.pinion_torque: [50, 150]
replicates: {count: 12, first_seed: 0}   # 48 healthy members set the thresholds
duration_s: 2.0
transient_s: 0.2
topics: [sensor, tacho_pulses]
format: mcap
