# COLREGs protocol scorer (companion/scenario/scoring.py), in the style of Woerner et al. (2018),
# "Quantifying protocol evaluation for autonomous collision avoidance", Autonomous Robots 43(4).
# We could not obtain that paper's exact formulas or numbers: the penalty TERMS are theirs (safety from
# the range at CPA, delay of action, a change too small to be readily apparent, the head-on port turn,
# the give-way vessel crossing ahead, the stand-on vessel's course/speed maintenance); every number
# below is OUR choice, with its reason, unless a source is named. Degrees, metres, seconds.
# docs/scoring.md explains each term.
scoring:
  # Nominal own-ship course/speed: the mean over the first seconds of the run.
  nominal_window_s: 5.0
  # Onset of an action: the first course change >= 5 deg or speed change >= 10 % from nominal
  # (above a course controller's wander in calm water, below any deliberate alteration).
  onset_course_deg: 5.0
  onset_speed_frac: 0.1
  # Action is required of a vessel with a duty to act only if, sailing on unchanged, the two would pass
  # closer than this: Paper I Table 2 d_CPA entry criterion (900 m).
  action_required_d_cpa_m: 900.0
  # Safety from the range at CPA (Woerner's piecewise-linear form; our ranges): 1 from r_safe_m up,
  # 1 - gamma_near_miss at r_near_miss_m, 0 at r_collision_m and closer.
  # 200 m and 100 m: issue 14's acceptance (median closest pass >= 200 m, none under 100 m);
  # 15 m: about the sum of the half-lengths of a Telemetron-class boat and a 20 m vessel.
  r_safe_m: 200.0
  r_near_miss_m: 100.0
  r_collision_m: 15.0
  gamma_near_miss: 0.5
  # Delay of action (Rules 8(a), 16 "early"): no penalty if the action began at least t_early_s before
  # the CPA predicted at onset OR at least r_early_m away; full penalty at t_late_s AND r_late_m.
  # 180 s / 60 s: a 2-3 minute margin is what Paper I's mid level gets (t_CPA entry 270 s), 60 s is the
  # short-term layer's emergency horizon; 2000 m / 600 m bound slow-closing (overtaking) encounters.
  t_early_s: 180.0
  t_late_s: 60.0
  r_early_m: 2000.0
  r_late_m: 600.0
  # Readily apparent (Rule 8(b)): a course change of 30 deg or a speed change of 50 % (halving speed)
  # earns no penalty; the penalty falls linearly to zero change (after Cockcroft & Lameijer's guidance
  # that alterations of 30 deg or more are apparent on radar; our reading).
  apparent_course_deg: 30.0
  apparent_speed_frac: 0.5
  # Head-on (Rule 14): a port course change within port_deadband_deg costs nothing, from port_full_deg
  # on it costs everything and is serious.
  port_deadband_deg: 5.0
  port_full_deg: 15.0
  # Give-way and overtaking vessel crossing the other's bow (Rules 15, 13): no penalty from
  # ahead_ok_m ahead of her on, full (and serious) at ahead_serious_m and closer.
  ahead_ok_m: 1500.0
  ahead_serious_m: 500.0
  # Overtaking (Rule 13(d)): the duty to keep out of the way lasts "until she is finally past and clear";
  # crossing the overtaken vessel's course line ahead of her costs nothing from this distance on (the
  # interpreter holds the OT label to the same range: config/colregs.yaml ot_clear_range_m, the mid
  # level's 600 m ellipse), falling to the full, serious penalty at ahead_serious_m.
  overtaking_clear_m: 600.0
  # Stand-on (Rule 17(a)(i)): course/speed kept within the deadband cost nothing, a change of the full
  # amount costs everything. The duty to stand on ends (Rule 17(a)(ii), (b)) when the time to the CPA, as
  # predicted at that moment from the states then (straight lines, as the stand-on vessel judges it; not
  # the run's CPA, which her own slowing down moves later), falls below stand_on_free_t_s or the range
  # below stand_on_free_r_m (2 x Paper I's d_crit 225 m).
  stand_on_course_deadband_deg: 5.0
  stand_on_course_full_deg: 20.0
  stand_on_speed_deadband_frac: 0.1
  stand_on_speed_full_frac: 0.3
  stand_on_free_t_s: 60.0
  stand_on_free_r_m: 450.0
  # With several vessels the stand-on duty also ends when own ship must keep out of the way of another
  # one (head-on, give-way, overtaking) with a risk of collision: Rule 17(a)(i) speaks of "two vessels",
  # and meeting one duty means leaving the other (Rule 2(b)); the planner frees itself the same way
  # (config/colregs.yaml stand_on). The other duty counts from the interpreter's entry criterion: predicted
  # d_CPA < action_required_d_cpa_m and 0 <= t_CPA <= duty_t_cpa_s (Paper I Table 2: 270 s). The 17(c)
  # port-turn term is kept. The same criterion is the "risk of collision" during which a port turn counts
  # (Rules 14(a), 17(c)): not a vessel still 5 minutes away.
  duty_t_cpa_s: 270.0
  # Weights w of the penalty terms: a rule's score is S_safety * prod(1 - w * P).
  w_delay: 0.5
  w_apparent: 0.5
  w_port: 1.0
  w_ahead: 1.0
  w_stand_on_course: 1.0
  w_stand_on_speed: 1.0
  w_stand_on_port: 1.0
