# The issue-15 campaign: 1000+ short single- and multi-target encounters with radar noise, short-term
# layer only (BC-MPC), one seed each. Targets start about 1.8 km away (the radar sees 1.5 km), the CPA
# comes within 3 min and the run ends 50 s after it. Run:
#   companion campaign run config/campaigns/encounters-1000.yaml --workers 2
name: encounters-1000
description: single-target sweeps over relative bearing and course, COLREGs-type draws, 2-3 target
  combinations and DNV trafficgen situations; radar (PDAF, no retrodiction) with Paper D noise
sensors: radar-raw
encounter: {own_speed_mps: 5.0, range_m: 1800, max_time_to_cpa_s: 180, after_cpa_s: 50, target_length_m: 20}
seeds: {first: 1, count: 1}
worst: 10
configurations:
  - {name: short-bcmpc, layer: bcmpc, layers: short}
generators:
  # the polar grid: every 15 deg of relative bearing x every 30 deg of relative course (infeasible skipped)
  - kind: single
    bearing_deg: [-165, -150, -135, -120, -105, -90, -75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75, 90, 105,
                  120, 135, 150, 165, 180]
    course_deg: [0, 30, 60, 90, 120, 150, 180, 210, 240, 270, 300, 330]
    speed_mps: [3.0, 6.0, 9.0]
    cpa_offset_m: [0, 50]
  # draws per COLREGs type with CPA offsets and a target manoeuvre in some
  - kind: encounters
    types: [head-on, crossing-give-way, crossing-stand-on, overtaking, overtaken]
    count: 100
    cpa_offset_m: [-100, -50, 0, 50, 100]
    manoeuvres: [null, null, {time_s: 60, course_change_deg: 30}, {time_s: 60, course_change_deg: -30}]
    seed: 15
  # 2-3 targets meeting us together
  - kind: multi
    count: 300
    targets: [2, 3]
    types: [head-on, crossing-give-way, crossing-stand-on, overtaking, overtaken]
    cpa_offset_m: [-60, 0, 60]
    seed: 16
  # DNV trafficgen with its own encounter settings (own ship 10 kn, 3 min vector time)
  - kind: trafficgen
    situations: [[head-on], [crossing-give-way], [crossing-stand-on], [overtaking-give-way],
                 [head-on, crossing-give-way], [crossing-stand-on, head-on]]
    own_speed_kn: 10
    vector_time_min: 3
    seed: 2
variations:
  radar_noise_m: [6.86]
