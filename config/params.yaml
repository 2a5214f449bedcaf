# Live tunings of the companion a ground station may read and set over the MAVLink parameter protocol on
# the companion's component (191): `param show CMP_*` / `param set` (docs/link.md). Each id (at most 16
# characters) names a field of a config dataclass (target: section.field, [i] for an element of a tuple);
# its range is the field's param(min, max), which min/max here may narrow, never widen. A set takes effect
# at once and persists in link.params_overlay_file.
params:
  CMP_CRUISE_SPD:
    target: autonomy.default_speed_mps
    min: 0.5
    max: 15.0
    doc: desired speed of legs without DO_CHANGE_SPEED (m/s), from the next leg on
  CMP_BC_SAFE_A:
    target: bcmpc.a_m[1]
    min: 20.0
    max: 1000.0
    doc: BC-MPC safety ellipse major axis (m), Paper F/H ship domain
  CMP_BC_SAFE_B:
    target: bcmpc.b_m[1]
    min: 10.0
    max: 500.0
    doc: BC-MPC safety ellipse minor axis (m)
  CMP_BC_COLREGS:
    target: bcmpc.d_colregs_m
    max: 500.0
    doc: BC-MPC COLREGs starboard expansion of the ship domain (m)
  CMP_KP_U:
    target: control.speed_course.kp_u
    max: 3.0
    doc: FF-FB-C speed gain k_pU (Paper E eq. 20)
  CMP_KP_CHI:
    target: control.speed_course.kp_chi
    max: 2.0
    doc: FF-FB-C course gain k_pchi (Paper E eq. 20)
  CMP_MID_PERIOD:
    target: mid_level.period_s
    min: 10.0
    max: 600.0
    doc: mid-level MPC period (s), from its next run (layers mid/full only)
  CMP_LOG_REF_N:
    target: autonomy.log_reference_every
    max: 100
    doc: decision log keeps every n-th controller reference
