# COLREGs Rules 13 and 17, being overtaken: a faster vessel comes up from dead astern on own ship's line and
# does not keep out of the way (the one collision of the encounters-1000 campaign was a vessel overtaking from
# astern; that case itself started her 18.6 m astern, inside the radar's 20 m minimum range, so it is not
# reproducible as an encounter: see tests/campaign/test_generators.py). Own ship stands on (17(a)(i)) until
# 17(a)(ii)/(b) lets, then makes, her act; radar tracks, the short-term layer alone as in the campaign.
name: rule-17-overtaken
description: Rules 13/17, an 11 m/s vessel overtaking from 700 m dead astern ignores own ship (5 m/s).
duration_s: 130
layers: short
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: overtaker, colregs: none, north_m: -700, east_m: 0, course_deg: 0, speed_mps: 11, length_m: 20, width_m: 5}
sensors:
  mode: radar-raw
