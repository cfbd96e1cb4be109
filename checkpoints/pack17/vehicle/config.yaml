model:
  hidden_size: 64
  num_features: 30
  subgraph_depth: 2
  subgraph_heads: 2
  global_heads: 1
  goal_heads: 1
  future_steps: 80
  dt_s: 0.1
  horizons_s:
  - 3.0
  - 5.0
  - 8.0
  coord_scale: 0.1
  encoder: scene
  global_radius_m: 50.0
  goal_radius_m: 12.0
  goal_context: shared
  goal_bump: softplus
  map_context: map
  goal_target: mlp
  goal_route: element
data:
  agent_type: vehicle
  source: files
  train_dir: runs/pack10/data/vehicle/train
  val_dir: runs/pack10/data/vehicle/val
  cache_dir: runs/pack10/cache
  synth_train_scenes: 512
  synth_val_scenes: 64
  synth_seed: 0
  synth: {}
  num_workers: 0
  shuffle_buffer_scenes: 32
  train_max_goals: 1024
  vectoriser:
    radius_m: 80.0
    center_ahead_m: 30.0
    history_steps: 11
    point_spacing_m: 1.0
    points_per_segment: 10
    include_road_edges: true
    include_road_lines: true
    include_crosswalks: true
    submap_horizon_s: 8.0
    submap_speed_factor: 1.2
    submap_margin_m: 20.0
    frame: polyline
    lane_route: false
  goals:
    mode: dense
    spacing_m: 1.0
    lattice: scene
    sparse_spacing_m: 3.0
    include_driveways: true
    include_crosswalks: false
    free_space_radius_m: 3.0
    fallback_radius_m: 15.0
    fallback_horizon_s: 8.0
    envelope_horizon_s: 8.0
    envelope_spacing_m: 2.0
    envelope_accel_mps2: 2.0
    envelope_lat_accel_mps2: 2.5
    envelope_min_turn_radius_m: 5.0
    envelope_margin_m: 1.0
    envelope_margin_per_m: 0.03
    own_position: true
  augment:
    map_attribute_dropout: 0.3
    map_element_dropout: 0.15
    element_dropout_radius_m: 15.0
optim:
  name: adam
  lr: 0.0001
  route_lr_factor: 30.0
  momentum: 0.0
  lr_step_epochs: 2
  lr_gamma: 0.3
  weight_decay: 0.0
  grad_clip_norm: 0.0
loss:
  goal_weight: 1.0
  route_weight: 1.0
  completion_weight: 1.0
  smooth_l1_beta_m: 1.0
epochs: 4
batch_size: 32
micro_batch_size: 16
seed: 0
device: cpu
out_dir: runs/pack17/vehicle
log_every_steps: 10
max_val_scenes: 16
decode:
  smooth_degree: 4
  nms_radius_m:
  - 4.0
  - 10.0
  - 17.0
  set_nms_radius_m: 5.0
  reach_speed_factor: 1.0
  reach_accel_mps2: 2.0
tensorboard: false
init_weights: checkpoints/pack15/vehicle/best.pt
precision: fp32
checkpoint_every_steps: 40
max_steps: 0
dist_timeout_s: 1800.0
