"""The model's keys: the operating point, the pair's geometry, masses, supports, mesh,
materials, surface and friction, the model's switches and the solver. Values are SI
unless the key's suffix says otherwise (``_mm``, ``_deg``, ``_um``, ``_rpm``, ``_cp``,
``_kgmm2``): geometry keys keep the units gear tables are written in, because that is how
users copy them from drawings; the model converts once (model/geometry.py)."""

from __future__ import annotations

from dataclasses import replace

from gear_vib_node.schema.param import Param

PHYSICS: tuple[Param, ...] = (  # the pair and its operating point
    Param("operating.speed_rpm", "float", 1000.0, "rpm",
          "Mean pinion (driver) speed n1; the pinion rotation is prescribed.",
          lo=0.0, hi=30000.0, lo_open=True, live=True),
    Param("operating.pinion_torque", "float", 50.0, "N*m",
          "Nominal input torque T1 on the pinion. The gear carries the resisting load torque "
          "T2 = T1*Z2/Z1 (ideal ratio), constant in time.",
          lo=0.0, hi=1.0e5, live=True),
    Param("operating.speed_fluctuation_hz", "float", 0.0, "Hz",
          "Base frequency w/(2*pi) of the harmonic pinion speed fluctuation (Eq. 1); a drive's "
          "speed ripple lies at shaft and motor frequencies, well below 1 kHz.",
          lo=0.0, hi=1000.0),
    Param("operating.speed_fluctuation_amplitudes", "float_list", [], "-",
          "Relative amplitudes lambda_i of harmonics i=1,2,.. of the pinion speed; "
          "empty means constant speed.", lo=0.0, hi=0.5, hi_open=True),
    Param("operating.speed_ramp_rpm_per_s", "float", 0.0, "rpm/s",
          "A live (or scenario) speed change ramps at this rate, the angle the exact "
          "integral and the acceleration in the equations; 0 = a step.", lo=0.0,
          hi=1e6, live=True),
    Param("operating.torque_noise_nm", "float", 0.0, "N*m",
          "Random load: standard deviation of an Ornstein-Uhlenbeck fluctuation of the "
          "pinion torque (the gear's load carries it by the ratio); 0 = none. The same "
          "however the run is cut into chunks.", lo=0.0, hi=1e4),
    Param("operating.torque_noise_time_s", "float", 0.05, "s",
          "Random load: correlation time of the fluctuation (sampled every tenth of it, "
          "within 10 us .. 1 ms).", lo=1e-4, hi=100.0),
    Param("operating.torque_noise_seed", "int", 0, "-",
          "Random load: seed of its counter-based draw.", lo=0, hi=2**31 - 1),
    Param("operating.speed_fluctuation_phases", "float_list", [], "rad",
          "Phases phi_i of the speed harmonics; missing entries are 0.",
          lo=-100.0, hi=100.0),
    Param("gear.teeth_pinion", "int", 23, "-", "Number of teeth Z1 of the pinion (driver).",
          lo=6, hi=400),
    Param("gear.teeth_gear", "int", 47, "-", "Number of teeth Z2 of the gear (driven).",
          lo=6, hi=1000),
    Param("gear.module_mm", "float", 2.5, "mm", "Normal module m_n.", lo=0.1, hi=100.0),
    Param("gear.helix_angle_deg", "float", 8.0, "deg",
          "Helix angle beta at the pitch circle (0 gives a spur pair).", lo=0.0, hi=45.0),
    Param("gear.pressure_angle_deg", "float", 20.0, "deg", "Normal pressure angle alpha_n.",
          lo=10.0, hi=35.0),
    Param("gear.face_width_mm", "float", 30.0, "mm", "Face width L (initial contact width).",
          lo=1.0, hi=1000.0, lo_open=False),
    Param("gear.addendum_factor", "float", 1.0, "-", "Addendum (tooth top height) factor h_a*.",
          lo=0.5, hi=1.5),
    Param("gear.dedendum_factor", "float", 1.25, "-",
          "Dedendum (root depth) factor h_f* of the generating rack: root radius r_f = "
          "r - h_f* m_n (potential-energy stiffness).", lo=1.0, hi=1.6),
    Param("gear.root_fillet_factor", "float", 0.38, "-",
          "Tip radius factor rho_f* of the generating rack (ISO 53 profile A: 0.38): the "
          "root fillet radius rho_f* m_n (potential-energy stiffness).", lo=0.0, hi=0.45),
    Param("gear.pinion_bore_mm", "float", 25.0, "mm",
          "Pinion bore (shaft) diameter: the inner radius of Sainsot's fillet foundation.",
          lo=1.0, hi=2000.0),
    Param("gear.gear_bore_mm", "float", 40.0, "mm",
          "Gear bore (shaft) diameter: the inner radius of Sainsot's fillet foundation.",
          lo=1.0, hi=4000.0),
    Param("gear.backlash_um", "float", 120.0, "um",
          "Nominal normal backlash 2*C_b; the model uses b0 = half of it per flank.",
          lo=0.0, hi=5000.0),
    Param("gear.centre_line_angle_deg", "float", 0.0, "deg",
          "Angle beta0 of the initial centre line (gear to pinion) from the x axis.",
          lo=-180.0, hi=180.0),
    Param("mass.pinion_kg", "float", 0.78, "kg", "Pinion mass m1.", lo=0.0, hi=1e5,
          lo_open=True),
    Param("mass.gear_kg", "float", 3.28, "kg", "Gear mass m2.", lo=0.0, hi=1e5, lo_open=True),
    Param("mass.pinion_inertia_kgmm2", "float", 501.6, "kg*mm^2",
          "Pinion polar inertia J1 (used only for the drive torque report).",
          lo=0.0, hi=1e10, lo_open=True),
    Param("mass.gear_inertia_kgmm2", "float", 8748.0, "kg*mm^2", "Gear polar inertia J2.",
          lo=0.0, hi=1e10, lo_open=True),
    Param("supports.bearing_stiffness", "float", 5.0e8, "N/m",
          "Radial bearing stiffness k_b (x and y), in series with the shaft.",
          lo=0.0, hi=1e13, lo_open=True),
    Param("supports.shaft_stiffness_xy", "float", 6.17e6, "N/m",
          "Lateral shaft stiffness k_j (x and y), in series with the bearing.",
          lo=0.0, hi=1e13, lo_open=True),
    Param("supports.axial_stiffness", "float", 5.0e8, "N/m", "Axial (z) support stiffness.",
          lo=0.0, hi=1e13, lo_open=True),
    Param("supports.damping_ratio", "float", 0.05, "-",
          "Support damping ratio xi_s; c = 2*xi_s*sqrt(m*k) per direction.", lo=0.0, hi=2.0),
    Param("mesh.damping_ratio", "float", 0.025, "-",
          "Mesh damping ratio xi_m; c_m = 2*xi_m*sqrt(k_mean*J2/R2b^2).", lo=0.0, hi=2.0),
    Param("mesh.stiffness_model", "str", "contact_lines", "-",
          "contact_lines: time-varying, from the contact-line length scaled to ISO 6336-1; "
          "potential_energy: tooth-resolved, from the bending, shear, axial, fillet-"
          "foundation and Hertz energies of each tooth pair; mean: the contact-line "
          "model's cycle mean (a time-invariant mesh, for linear checks).",
          choices=("contact_lines", "potential_energy", "mean")),
    Param("mesh.face_slices", "int", 20, "-",
          "Face-width slices of the potential-energy stiffness: each slice is a spur "
          "section with its own tables where a tooth varies across the face (faults); a "
          "healthy pair's slices are alike and are integrated exactly.", lo=20, hi=400),
    Param("mesh.fillet_foundation", "bool", True, "-",
          "Potential-energy stiffness: Sainsot's fillet-foundation compliance of each "
          "tooth (the rim's give under its root). false: each tooth's beam stands on a "
          "rigid base, as in Tian 2004 and Wu, Zuo & Parey 2008, so that a fault's "
          "stiffness drop can be set beside theirs (docs/FAULTS.md)."),
    Param("material.pinion_youngs_modulus_gpa", "float", 206.0, "GPa",
          "Young's modulus E1 of the pinion (potential-energy stiffness).", lo=1.0,
          hi=1000.0),
    Param("material.gear_youngs_modulus_gpa", "float", 206.0, "GPa",
          "Young's modulus E2 of the gear (potential-energy stiffness).", lo=1.0, hi=1000.0),
    Param("material.pinion_poisson_ratio", "float", 0.3, "-",
          "Poisson's ratio nu1 of the pinion (potential-energy stiffness).", lo=0.0,
          hi=0.5, hi_open=True),
    Param("material.gear_poisson_ratio", "float", 0.3, "-",
          "Poisson's ratio nu2 of the gear (potential-energy stiffness).", lo=0.0, hi=0.5,
          hi_open=True),
    Param("mesh.iso_cm", "float", 0.8, "-", "ISO 6336-1 theoretical-to-real factor C_M.",
          lo=0.1, hi=2.0),
    Param("mesh.iso_cr", "float", 1.0, "-", "ISO 6336-1 gear blank factor C_R (1 = solid).",
          lo=0.1, hi=2.0),
    Param("mesh.iso_cb", "float", 0.975, "-", "ISO 6336-1 basic rack factor C_B.",
          lo=0.1, hi=2.0),
    Param("surface.ra_um", "float", 0.1, "um",
          "Arithmetic mean roughness Ra. Benedict-Kelley needs S = 1.1*Ra < 1.27 um.",
          lo=0.0, hi=1.27 / 1.1, hi_open=True, live=True,
          why="Benedict-Kelley friction needs S = 1.1*Ra below 1.27 um"),
    Param("surface.fractal_dimension", "float", 1.1, "-",
          "Weierstrass-Mandelbrot fractal dimension D.", lo=1.0, hi=2.0, lo_open=True,
          hi_open=True, live=True),
    Param("surface.fractal_gamma", "float", 1.5, "-",
          "W-M frequency ratio gamma (> 1).", lo=1.0, hi=4.0, lo_open=True),
    Param("surface.fractal_n_low", "int", 0, "-", "Lowest W-M index n_l.", lo=0, hi=30),
    Param("surface.fractal_n_high", "int", 6, "-",
          "Highest W-M index n_h; the top wave count round(N_s*gamma^n_h) per mesh cycle "
          "bounds the solver's work.", lo=0, hi=40),
    Param("surface.fractal_ns", "float", 2.0, "-",
          "W-M base wave count N_s per mesh cycle.", lo=0.0, hi=100.0, lo_open=True),
    Param("friction.viscosity_cp", "float", 10.0, "cP",
          "Dynamic oil viscosity nu0 in the Benedict-Kelley formula.", lo=0.0, hi=1e4,
          lo_open=True),
    Param("friction.min_sliding_speed", "float", 0.02, "m/s",
          "Floor on |V_s| inside the Benedict-Kelley logarithm (pitch-point regularisation).",
          lo=0.0, hi=10.0, lo_open=True),
    Param("friction.sign_speed", "float", 0.005, "m/s",
          "Width v_eps of the smoothed sign tanh(V_s/v_eps) of the friction force.",
          lo=0.0, hi=10.0, lo_open=True),
    Param("friction.mu_min", "float", 0.0, "-", "Lower clamp on the friction coefficient.",
          lo=0.0, hi=1.0),
    Param("friction.mu_max", "float", 0.2, "-", "Upper clamp on the friction coefficient.",
          lo=0.0, hi=1.0),
)

SWITCHES: tuple[Param, ...] = (  # what the model includes, and the solver
    Param("model.kind", "str", "present", "-",
          "present: time-varying centre distance, pressure angle, backlash and contact "
          "geometry; traditional: all of them fixed at nominal (the paper's Ref. [29]).",
          choices=("present", "traditional")),
    Param("model.friction", "bool", True, "-", "Sliding friction on the tooth flanks.",
          live=True),
    Param("model.fractal", "bool", True, "-", "Fractal (W-M) backlash from roughness.",
          live=True),
    Param("model.gravity", "bool", True, "-", "Gravity along -y on both gears."),
    Param("solver.rtol", "float", 1e-5, "-", "Relative tolerance of the adaptive RK.",
          lo=1e-13, hi=1e-2),
    Param("solver.atol", "float", 1e-9, "m",
          "Absolute tolerance on displacements (velocities are scaled by the mesh "
          "angular frequency).", lo=1e-16, hi=1e-4),
    Param("solver.max_step_s", "float", 1e-4, "s",
          "Largest step the solver may take (at least 1 us: smaller caps only cost time; "
          "the error control shortens steps where needed).", lo=1e-6, hi=1.0),
    Param("solver.steady_state", "bool", False, "-",
          "Before output, run until two consecutive mesh cycles of dte_loa differ by less "
          "than solver.steady_tol_m (the paper's criterion).", ),
    Param("solver.steady_tol_m", "float", 1e-8, "m", "Steady-state tolerance on dte_loa.",
          lo=0.0, hi=1e-3, lo_open=True),
    Param("solver.steady_max_s", "float", 10.0, "s",
          "Give up on steady state after this much simulated time.", lo=0.0, hi=600.0,
          lo_open=True),
)


# other names for keys, as papers and gear tables write them: "Did you mean" offers the key
ALIASES = {
    "operating.speed_rpm": ("n1", "rpm", "speed", "pinion_speed_rpm"),
    "operating.pinion_torque": ("t1", "torque", "input_torque"),
    "gear.teeth_pinion": ("z1", "pinion_teeth", "teeth1"),
    "gear.teeth_gear": ("z2", "gear_teeth", "teeth2"),
    "gear.module_mm": ("mn", "module", "normal_module_mm"),
    "gear.helix_angle_deg": ("beta", "helix_angle"),
    "gear.pressure_angle_deg": ("alpha", "alpha_n", "pressure_angle"),
    "gear.face_width_mm": ("width", "face_width"),
    "surface.ra_um": ("ra", "roughness"),
    "surface.fractal_dimension": ("fractal_d",),
    "mass.pinion_kg": ("m1",),
    "mass.gear_kg": ("m2",),
}
PHYSICS = tuple(replace(p, aliases=ALIASES.get(p.key, ())) for p in PHYSICS)
