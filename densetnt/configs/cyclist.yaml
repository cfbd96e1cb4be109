# DenseTNT recipe for cyclist targets (paper: batch 64, Adam, 16 epochs, lr 1e-3 x 0.3 every 5 epochs, hidden 128).
# Override any key from the command line: densetnt train --agent-type cyclist --set optim.lr=3e-4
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
  agent_type: cyclist
  source: files
  num_workers: 2
  # goal candidates: every key not given here takes GoalConfig.for_agent_type("cyclist")
  # real roads (issue 17): the submap reaches the 8 s endpoint of a fast target (capsule), goal candidates
  # include the kinematic envelope (futures the map does not hold), and training drops map attributes (30 %
  # of scenes) and the map around a target's future (15 %) as other map sources and real map tiles do
  vectoriser:
    submap_horizon_s: 8.0
  goals:
    mode: dense
    envelope_horizon_s: 8.0
    envelope_accel_mps2: 1.5
    envelope_min_turn_radius_m: 3.0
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
out_dir: runs/cyclist
max_val_scenes: 32
decode:
  smooth_degree: 4     # completed trajectories projected onto quartics through the goals (docs/real-roads.md)
