# The machine-readable contract for every topic gear_vib_node publishes.
# The node builds its publishers and array layouts from this file, `gear-vib topics`
# and `gear-vib echo` read it, and tests check live messages against it.
# msgs_doc/README.md is generated from it (`gear-vib topics --doc`); a test keeps it current.
# Channel units come from gear_vib_node/contract/channels.py. Each qos is the default of the
# schema's qos.<topic>.reliability and qos.<topic>.depth parameters (the node's publishers).
version: 1
epoch: >-
  The t column is simulation time, in seconds since the start of the run (t = 0 at the
  static equilibrium). Stamps (/clock, the /diagnostics header) and MCAP log_time are on
  the recording epoch: the wall-clock time at which the stream started (Unix time, UTC)
  plus the simulation time, so that Foxglove and ros2 bag show real dates; at
  realtime.factor 1 they track the wall clock. The start is in the MCAP metadata
  (start_time_ns, start_time) and the npz (start_time_ns); gear-vib simulate takes it
  from --start-time (default: now).
topics:
  dte:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: samples
    rate: one message per chunk (output.chunk_s; 20 Hz at the default 0.05 s)
    channels: [t, dte_loa, dte_oloa, dte_loa_rate]
    description: Dynamic transmission error along and off the line of action.
  mesh_force:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: samples
    rate: one message per chunk
    channels: [t, mesh_force, mesh_stiffness, backlash, contact_pairs, fractal_backlash,
               centre_distance, pressure_angle, tooth_pinion, tooth_gear]
    description: >-
      Mesh force with the meshing state that sets it, and which teeth are in mesh (the
      pair that entered the zone of action first of those in contact).
  friction_force:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: samples
    rate: one message per chunk
    channels: [t, friction_force, mu, drive_torque]
    description: Sliding friction, the friction coefficient and the drive torque.
  acceleration:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: samples
    rate: one message per chunk
    channels: [t, acc_x1, acc_y1, acc_z1, acc_x2, acc_y2, acc_z2, acc_theta2]
    description: >-
      Accelerations of the six translations and the gear's rotation, from the equations of
      motion (what an accelerometer on each bearing housing would see, gravity excluded).
  rotation:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: samples
    rate: one message per chunk
    channels: [t, angle_pinion, angle_gear, speed_pinion, speed_gear]
    description: >-
      Unwrapped rotation angles and speeds of both gears, so that a recording can be
      resampled per revolution (order tracking, time-synchronous averaging). The pinion's
      angle is 0 at t = 0, where its tooth 0 enters the zone of action.
  tacho:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: tacho
    rate: one message per chunk
    channels: [t, tacho_pinion, tacho_gear]
    description: >-
      The tachometers' pulse trains sampled at the output rate, as a data logger records a
      keyphasor or an encoder (tacho.pulses_per_rev, tacho.shafts, tacho.duty,
      tacho.high_v, tacho.angle_deg).
  tacho_pulses:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: reliable, depth: 10}
    kind: pulses
    rate: one message per chunk that holds a pulse, one row per pulse in it
    channels: [t, shaft, pulse]
    description: >-
      The exact time of every rising edge of the tachometers, found between the samples:
      the speed from two of them is the model's to rounding, and order tracking may use
      them instead of the angle channels.
  sensor:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: sensor
    rate: >-
      one message per chunk that completes a sensor sample, at the sensor rate
      (output.sample_rate_hz / sensor.decimation: 25.6 kHz, 1280 rows per default chunk)
    channels: [t, pinion_bearing_y, gear_bearing_y]
    description: >-
      What a DAQ records from accelerometers on the gearbox (measurement/,
      docs/MEASUREMENT.md): the bearings' forces through the housing's modes (or a body's
      acceleration), the sensor's resonance, IEPE high-pass, range and noise, the
      anti-alias filter and the ADC. The columns are t, then one per entry of
      sensor.locations (location_direction, in m/s^2; with sensor.output volts or both,
      location_direction_v in V); the defaults are listed here. The filter's delay is
      removed: a row is aligned with the model's channels at the same t, and the stream
      runs about 1.1 ms behind the model. An offline run (gear-vib simulate, a dataset)
      is simulated 1.1 ms past its end, so its last message brings the sensor up to the
      last model sample (duration x the sensor rate rows); the node's stream has no end.
      The rate is in each MCAP file's gear_vib_node metadata and the npz, as
      sensor_rate_hz (sample_rate_hz is the model's). No topic when sensor.locations is
      empty.
  condition:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: reliable, depth: 10}
    kind: condition
    rate: one message per chunk, a row at its start and one at each change within it
    channels: [t, speed_rpm, pinion_torque, ra_um, crack_depth_mm, spall_depth_um,
               spall_length_mm, spall_width, pitting_area, pitting_depth_um, tip_loss_mm,
               missing_tooth, wear_depth_um, pinion_eccentricity_um, gear_eccentricity_um,
               pinion_unbalance_g_mm, gear_unbalance_g_mm, bearing_defect_mm,
               bearing_defect_depth_um, bearing_defect_angle_deg, bearing_slip,
               misalignment_um, misalignment_deg]
    description: >-
      The ground truth of each chunk: the operating point, the roughness and every live
      fault parameter (each severity and what may change with it) in force while it was
      computed (t is the chunk's first sample), in the keys' own units; missing_tooth is
      1 or 0. A recording alone tells what was wrong with the gear, and when: it is
      always recorded, and each MCAP file's metadata record gear_vib_condition lists its
      changes. Where the faults sit (gear, tooth, the bearing and its race) and every
      other parameter are in the recording's gear_vib_node metadata.
  spectrum:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: reliable, depth: 5}
    kind: spectrum
    rate: >-
      one message every spectrum.every_chunks chunks (0.2 s at the defaults), once
      spectrum.length samples have been simulated
    channels: [frequency, acc_x1, acc_y1, acc_z1, acc_x2, acc_y2, acc_z2, acc_theta2,
               dte_loa]
    description: >-
      Single-sided amplitude spectra over the last spectrum.length samples: mean removed,
      Hann window, scaled by 2/sum(window) (1/sum at DC and Nyquist), so a sinusoid of
      amplitude A shows a peak of height A in the channel's own unit. Bin k is at
      k*fs/spectrum.length Hz; rows run from 0 Hz to fs/2.
  summary:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: reliable, depth: 10}
    kind: summary
    rate: one message per chunk (view.summary; on by default)
    channels: [dte_loa, dte_oloa, dte_loa_rate, mesh_force, mesh_stiffness, backlash,
               contact_pairs, fractal_backlash, centre_distance, pressure_angle, tooth_pinion,
               tooth_gear, friction_force, mu, drive_torque, acc_x1, acc_y1, acc_z1, acc_x2,
               acc_y2, acc_z2, acc_theta2, angle_pinion, angle_gear, speed_pinion,
               speed_gear, pinion_bearing_y, gear_bearing_y]
    description: >-
      Statistics of each chunk, for trends over time in Foxglove's and PlotJuggler's
      plots without configuration: one row per statistic (dim[0] label
      rms,peak,peak_to_peak,crest_factor,kurtosis), one column per channel of the sample
      streams in msgs_doc's order, then the sensor topic's columns (those listed are the
      defaults); value i of data is statistic i // columns of channel i % columns. RMS is
      sqrt(mean(x^2)) (the mean included), peak max |x|, crest factor peak / RMS,
      kurtosis the normalised 4th central moment (3 for Gaussian noise); NaN where a
      statistic is undefined (a constant channel's kurtosis, no sensor sample in the
      chunk). The model's channels over the chunk's samples; the sensor's over the rows
      of the sensor message of the same chunk.
  waveform/{topic}/{channel}:
    type: std_msgs/msg/Float64MultiArray
    qos: {reliability: best_effort, depth: 10}
    kind: waveform
    rate: one message per message of its topic, for each entry topic.channel of view.waveforms
    description: >-
      One channel of one topic alone, so that Foxglove's array-index plot draws it as a
      waveform (the sample streams interleave their channels): e.g.
      /waveform/sensor/pinion_bearing_y holds the chunk's samples of that sensor column,
      /waveform/spectrum/acc_y1 the amplitude of each bin. The layout is msgs_doc's with
      one column: dim[0] label "sample" (or "frequency" for a spectrum), dim[1] label the
      channel with its unit (pinion_bearing_y[m/s^2]); the message's time is its source
      message's (the first sample's). Optional: none unless view.waveforms names them.
  audio:
    type: foxglove_msgs/msg/RawAudio
    qos: {reliability: reliable, depth: 10}
    kind: audio
    rate: one message per sensor message (view.audio; none by default)
    description: >-
      One sensor column as sound for Foxglove's Audio panel: pcm-s16, mono, little-endian,
      at the sensor rate (25.6 kHz at the defaults); sample = round(32767 x value /
      view.audio_full_scale_ms2), clipped to +-32767. timestamp is the first sample's
      time on the recording epoch. Recorded only (MCAP, from the node and gear-vib
      simulate), since foxglove_msgs is not installed for ROS here; each file's metadata
      record gear_vib_audio gives the column, the rate and the scale (m/s^2 per count).
  /diagnostics:
    type: diagnostic_msgs/msg/DiagnosticArray
    qos: {reliability: reliable, depth: 10}
    kind: diagnostics
    rate: diagnostics.period_s (1 Hz by default)
    description: >-
      One DiagnosticStatus named "gear_vib_node: simulation" (hardware_id the node name):
      level OK; WARN when chunks overran their deadline in the last period, when a
      sensor clipped in the last period, or when the target factor is beyond what the machine computes (the stream then runs as fast as
      possible); ERROR when the solver failed in the last period, and for as long as the
      node was asked to record and is not recording (the message says why).
    keys:
      sim_time_s: simulated time at the end of the last published chunk (s)
      realtime_factor_target: realtime.factor (1 = wall clock, 0 = as fast as possible)
      realtime_factor_achieved: simulated s per wall s over the last period
      chunks_published: chunks published since start
      compute_ms_mean: mean wall time to compute one chunk over the last period (ms)
      compute_ms_max: largest wall time to compute one chunk over the last period (ms)
      publish_lag_ms_max: largest lateness of a publication against its deadline (ms)
      publish_jitter_ms_p50: median lateness of publication against the deadline, whole run (ms)
      publish_jitter_ms_p99: 99th percentile of that lateness, whole run (ms)
      overruns: chunks, since start, not ready by their deadline although they were computed in less than their paced duration
      saturated_chunks: chunks, since start, whose computation took longer than their paced duration (the factor is beyond the machine)
      solver_steps: accepted solver steps since start
      solver_rejected: rejected solver steps since start
      recording: off (not asked to record), recording, or failed (asked to record and not recording)
      recording_detail: the recording's target, or why it is not recording
      errors: errors since start (solver failures; rejected updates are not errors)
      last_error: the last error's message, or empty
      clipped_<sensor>_sensor: per sensor of the sensor topic (e.g. clipped_pinion_bearing_y_sensor), samples since start beyond its range (sensor.range_g), at the chain's internal rate
      clipped_<sensor>_adc: per sensor, sensor samples since start beyond the ADC's range (daq.full_scale_range_v)
  /clock:
    type: rosgraph_msgs/msg/Clock
    kind: clock
    rate: one message per chunk, only when node.publish_clock is true
    description: Simulation time at the end of each published chunk, on the epoch above.
