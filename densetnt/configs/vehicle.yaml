# DenseTNT recipe for vehicle targets (paper: batch 64, Adam, 16 epochs, lr 1e-3 x 0.3 every 5 epochs, hidden 128).
# Override any key from the command line: densetnt train --agent-type vehicle --set optim.lr=3e-4
model:
  hidden_size: 128
  subgraph_depth: 3
  subgraph_heads: 2
  global_heads: 1
  goal_heads: 1
  future_steps: 80
  dt_s: 0.1
  horizons_s: [3.0, 5.0, 8.0]
data:
  agent_type: vehicle
  source: files
  num_workers: 2
  # goal candidates: every key not given here takes GoalConfig.for_agent_type("vehicle")
  # real roads (issue 17): the submap reaches the 8 s endpoint of a fast target (capsule), goal candidates
  # include the kinematic envelope (futures the map does not hold), and training drops map attributes (30 %
  # of scenes) and the map around a target's future (15 %) as other map sources and real map tiles do
  vectoriser:
    submap_horizon_s: 8.0
  goals:
    mode: dense
    envelope_horizon_s: 8.0
  augment:
    map_attribute_dropout: 0.3
    map_element_dropout: 0.15
optim:
  lr: 0.001
  lr_step_epochs: 5
  lr_gamma: 0.3
loss:
  goal_weight: 1.0
  completion_weight: 1.0
epochs: 16
batch_size: 64          # global batch per optimizer step (all ranks)
micro_batch_size: 16    # targets per forward pass and rank (gradient accumulation); 0 = whole batch
out_dir: runs/vehicle
max_val_scenes: 32
# decoding (DecodeConfig keys): NMS radii at 3 / 5 / 8 s (speed-scaled x0.5-1.0) and the goal-set suppression
# radius, chosen for real roads by the rule of docs/real-roads.md section 6 (python scripts/select_decode.py; the
# waymo_gd tune half and 150 synthetic validation scenes, 2026-12-20): 4 / 10 / 17 m and 5 m against the synthetic
# choice 2.5 / 4.5 / 7.5 m and 3 m: tune-half minFDE@3/5/8s 1.29 / 3.13 / 7.04 -> 1.22 / 2.91 / 6.19 m, synthetic
# validation 1.42 / 3.27 / 7.53 -> 1.24 / 2.89 / 5.61 m (MR@3s 0.259 -> 0.259, @8s 0.351 -> 0.378). Full table in
# benchmarks/results/decode_selection/selection.json. Cyclists were mixed with vehicles and keep the defaults.
# Reach pruning as the kinematics of a car: the current speed plus up to 2 m/s^2 of acceleration, plus 5 m
# (instead of the default 5 m + 1.5 v dt, which a car starting from standstill leaves after 5 m): the true 3 / 5 /
# 8 s positions fall outside the reach for 0.2 % of the validation targets instead of 4.1 % (1000 scenes, seeds
# 100400-101399, 3470 targets), and the synthetic splits' metrics stay within 0.5 % (docs/method.md, Decoding).
decode:
  smooth_degree: 4     # completed trajectories projected onto quartics through the goals (docs/real-roads.md)
  nms_radius_m: [4.0, 10.0, 17.0]
  set_nms_radius_m: 5.0
  reach_speed_factor: 1.0
  reach_accel_mps2: 2.0
