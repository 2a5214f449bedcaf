# Tuning study: Paper H Table 2 with Paper F's transitional weight (4200, Paper F Table 2)
# on both split terms. Use with
#   companion scenario campaign config/scenarios/robustness-head-on-radar-raw.yaml --layers bcmpc \
#     --bcmpc-config config/scenarios/tuning/bcmpc-paper-f-transitional.yaml
bcmpc:
  w_tran_speed: 4200.0
  w_tran_course: 4200.0
