"""The channels the compiled model writes, per output sample, in the order of its output
slots (model/slots.OUT): every channel of the vocabulary but the time column.

Channels are only ever added, never renamed (contract/channels.py adds the time column,
the tachometer's, the sensors' and the condition's).
"""

from __future__ import annotations

from gear_vib_node.schema.channel import Channel

MODEL_CHANNELS: tuple[Channel, ...] = (
    Channel("dte_loa", "m", "dynamic transmission error delta_L along the line of action "
            "(includes the backlash: contact when dte_loa > backlash)"),
    Channel("dte_oloa", "m", "relative displacement delta_O off the line of action "
            "(the sliding direction)"),
    Channel("dte_loa_rate", "m/s", "rate of dte_loa, for phase portraits"),
    Channel("mesh_force", "N", "normal mesh force F_m (positive on the drive flank)"),
    Channel("friction_force", "N", "net sliding friction force F_f along the sliding "
            "direction, summed over the tooth pairs"),
    Channel("mesh_stiffness", "N/m", "instantaneous mesh stiffness k_m"),
    Channel("backlash", "m", "total backlash b_t = b0 + Delta_b cos(beta) + Delta_b_f"),
    Channel("fractal_backlash", "m", "fractal part Delta_b_f of the backlash"),
    Channel("contact_pairs", "1", "number of tooth pairs in the zone of action"),
    Channel("mu", "1", "friction coefficient, averaged along the contact lines"),
    Channel("drive_torque", "N*m", "torque the drive must supply to the pinion "
            "(mesh + friction + inertia)"),
    Channel("centre_distance", "m", "instantaneous centre distance d"),
    Channel("pressure_angle", "rad", "working transverse pressure angle a_n"),
    Channel("acc_x1", "m/s^2", "pinion acceleration, x"),
    Channel("acc_y1", "m/s^2", "pinion acceleration, y"),
    Channel("acc_z1", "m/s^2", "pinion acceleration, z (axial)"),
    Channel("acc_x2", "m/s^2", "gear acceleration, x"),
    Channel("acc_y2", "m/s^2", "gear acceleration, y"),
    Channel("acc_z2", "m/s^2", "gear acceleration, z (axial)"),
    Channel("acc_theta2", "rad/s^2", "gear angular acceleration (clockwise positive)"),
    Channel("angle_pinion", "rad", "pinion rotation angle theta1, unwrapped (0 at t = 0)"),
    Channel("angle_gear", "rad", "gear rotation angle theta2 = theta1 Z1/Z2 + u2/R2b, "
            "unwrapped, clockwise positive"),
    Channel("speed_pinion", "rad/s", "pinion angular speed"),
    Channel("speed_gear", "rad/s", "gear angular speed (clockwise positive)"),
    Channel("tooth_pinion", "1", "index of the pinion tooth in the pair that entered the "
            "zone of action first of those in contact (tooth 0 enters at t = 0); -1 "
            "when no pair is in contact"),
    Channel("tooth_gear", "1", "index of the gear tooth in that pair (gear tooth 0 meets "
            "pinion tooth 0 at t = 0); -1 when no pair is in contact"),
)
OUTPUTS: tuple[str, ...] = tuple(c.name for c in MODEL_CHANNELS)
