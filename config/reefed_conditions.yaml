# The validation case (200 kg, 60 m2, 40 m/s, 530 m, 3 deg) opened unreefed, and held reefed
# for 3 s at a tenth and at a fifth of its canopy area (docs/model.md, "The reefed stage"):
# `simulate_opening --conditions config/reefed_conditions.yaml --plot docs/img/reefed.png`
# draws docs/img/reefed_reefing.png. Every input not given keeps its default.
conditions:
  - {id: 1, group: reefing, reefing_drag_area_ratio: 0.0, reefing_duration_s: 0.0}
  - {id: 2, group: reefing, reefing_drag_area_ratio: 0.1, reefing_duration_s: 3.0}
  - {id: 3, group: reefing, reefing_drag_area_ratio: 0.2, reefing_duration_s: 3.0}
