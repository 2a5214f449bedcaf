# Hybrid (mid-level COLREGs MPC above the BC-MPC, Paper I) against the BC-MPC alone, on the same 50
# encounters (10 of each COLREGs type) with radar noise: 100 runs. Run:
#   companion campaign run config/campaigns/hybrid-vs-short.yaml --workers 2
name: hybrid-vs-short
description: the hybrid stack (layers mid) against the short-term layer alone, paired on the same encounters
sensors: radar-raw
encounter: {own_speed_mps: 5.0, range_m: 1800, max_time_to_cpa_s: 180, after_cpa_s: 50, target_length_m: 20}
seeds: {first: 1, count: 1}
worst: 6
configurations:
  - {name: short-bcmpc, layer: bcmpc, layers: short}
  - {name: hybrid-mid-bcmpc, layer: bcmpc, layers: mid}
generators:
  - kind: encounters
    types: [head-on, crossing-give-way, crossing-stand-on, overtaking, overtaken]
    count: 10
    cpa_offset_m: [-50, 0, 50]
    seed: 21
variations:
  radar_noise_m: [6.86]
