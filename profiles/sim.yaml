# scribe profile: everything simulated on this machine, no hardware (the default).
# Units are in the key names: mm, deg, s, ms, Hz, px. Angles are degrees here, radians in code.
# Frames: `base` = robot base (mm); `board` = writing surface, origin at the writing box's
# top-left corner, x right, y down the page, z into the board; `camera` = OpenCV camera frame.

robot:
  kind: elite-ec-emulated      # sim (in-process arm) | elite-ec (real controller) | elite-ec-emulated (our loopback emulator of the controller)
  model: ec66                  # ec63 | ec66 | ec612: default kinematics (DH) of the arm
  host: 127.0.0.1              # controller address; the emulator binds loopback
  control_port: 8055           # Elite EC JSON-RPC port
  monitor_port: 8056           # Elite EC state monitor port (125 Hz packets)
  control_rate_hz: 125         # one setpoint every 8 ms, the EC controller's cycle
  rpc_timeout_ms: 500          # timeout of every JSON-RPC call
  tt_lookahead_ms: 24          # transparent transmission: controller-side smoothing window (10..1000 ms); 3 points at 8 ms
  tt_smoothness: 0.1           # transparent transmission: smoothing gain (0..1)
  tt_response_enable: false    # false: the controller does not answer streamed points (throughput)
  home_joints_deg: [0, -90, 90, -90, -90, 0]   # approach/retract home, joint angles (deg)
  dh: null                     # optional override {d_mm, a_mm, alpha_deg} of the model's DH parameters
  limits:
    workspace_min_mm: [-700, -700, -50]   # pen tip must stay inside this box, base frame (mm)
    workspace_max_mm: [700, 700, 700]
    max_tool_speed_mm_s: 400              # largest commanded pen-tip speed
    max_tool_accel_mm_s2: 5000            # largest commanded pen-tip acceleration
    max_joint_step_deg: 1.5               # largest change of any joint between two setpoints
    joint_min_deg: [-360, -360, -165, -360, -360, -360]   # joint limits (deg)
    joint_max_deg: [360, 360, 165, 360, 360, 360]

pen:
  tool_offset_mm: [0, 0, 150]  # pen tip in the flange frame (the TCP offset)
  pen_down_depth_mm: 0.5       # how far the tip presses below the board surface while writing
  lift_height_mm: 8            # pen-up height above the board between strokes
  approach_height_mm: 40       # height above the board of the approach and retract points
  approach_speed_mm_s: 60      # speed of approach and retract
  travel_speed_mm_s: 80        # pen-up travel speed between strokes
  lift_time_s: 0.25            # time to lower or lift the pen

board:
  writing_box_origin_mm: [0, 0]   # writing box top-left corner, board frame
  writing_box_size_mm: [80, 80]   # writing box width, height
  glyph_margin_mm: 5              # free margin inside the writing box around the glyph
  base_from_board:                # nominal board pose in the base frame (sim start; before the first fix)
    position_mm: [-40, -480, 50]
    rpy_deg: [180, 0, 0]          # board z (into the board) points down: the board lies face up
  marker_dictionary: DICT_4X4_50  # ArUco dictionary
  marker_size_mm: 30              # marker side length
  markers:                        # marker ids and centres, board frame (mm)
    - { id: 0, center_mm: [-25, -25] }
    - { id: 1, center_mm: [105, -25] }
    - { id: 2, center_mm: [105, 105] }
    - { id: 3, center_mm: [-25, 105] }

camera:
  kind: sim                    # sim (pose measurements) | rendered (images + real detector, feature opencv) | opencv (real camera)
  device: "0"                  # device index or path (opencv)
  width_px: 640                # image size
  height_px: 480
  fps: 30                      # frame rate
  latency_ms: 40               # capture-to-estimate latency
  intrinsics:                  # pinhole model (D435 colour stream at 640x480)
    fx_px: 615
    fy_px: 615
    cx_px: 320
    cy_px: 240
    distortion: [0, 0, 0, 0, 0]   # OpenCV k1 k2 p1 p2 k3
  base_from_camera:            # camera pose in the base frame (hand-eye calibration)
    position_mm: [0, -480, 700]
    rpy_deg: [180, 0, 0]       # looking straight down
  sim_noise_mm: 0.2            # simulated pose noise, translation (1 sigma)
  sim_noise_deg: 0.1           # simulated pose noise, rotation (1 sigma)

tracking:
  filter: multi-model          # none | alpha-beta | multi-model (still and moving Kalman models, weighted by their fit)
  alpha: 0.85                  # alpha-beta position gain (0..1]
  beta: 0.5                    # alpha-beta velocity gain (0..2)
  predict: true                # predict the board pose to the command time
  loss_timeout_ms: 250         # no fresh estimate this long = tracking lost: pen lifts, session holds
  max_board_speed_mm_s: 150    # board faster than this = hold
  max_board_rate_deg_s: 90     # board rotating faster than this = hold
  max_reprojection_px: 2.0     # marker reprojection error above this = measurement rejected
  min_markers: 2               # fewest markers for a pose
  still_memory_frames: 40      # still board: filter memory grows to this many frames (less noise); 0 = fixed alpha, beta
  maneuver_sigma: 3            # residual (or 4-frame mean residual) beyond this many noise sigmas = the board moves: gains restart at alpha, beta
  smoothing_hz: 15             # setpoint smoother bandwidth; its lag is predicted away; the board motion it adds to the pen is capped at half max_tool_accel
  still_speed_mm_s: 10         # the board is still (memory may grow) below this estimated speed
  still_rate_deg_s: 5          # ... and below this estimated rotation rate
  expected_noise_mm: 0.2       # expected pose noise of the camera, translation (1 sigma)
  expected_noise_deg: 0.1      # expected pose noise of the camera, rotation (1 sigma)
  process_noise_mm2_s3: [0.003, 500]  # multi-model: white-acceleration density of each model (still, moving), translation
  process_noise_deg2_s3: [0.001, 100] # multi-model: the same, rotation (one entry per model)
  switch_probability: 0.005    # multi-model: chance per camera frame that the board changes model
  blend_ms: 0                  # spread each new estimate's correction over this long (0: at once; the smoother spreads it)
  velocity_decay_ms: 300       # the prediction lets the board's velocity decay with this time constant (a push ends); 0 = constant velocity
  measure_arm_delay: true      # predict the board by the arm's delay measured from its feedback (else the arm model's)

dmp:
  alpha_y: 25                  # spring gain
  beta_y: 6.25                 # damper (alpha_y / 4 = critically damped)
  alpha_x: 4.605170186         # phase decay (-ln 0.01: phase at 1 % at the end of the stroke)
  basis_count: 50              # basis functions per axis
  width_overlap: 0.8           # height at which neighbouring basis functions intersect (0..1)
  ridge: 1.0e-10               # ridge term of the fit, relative to the largest diagonal entry
  integrator: rk4              # rk4 | euler
  writing_speed_mm_s: 40       # mean pen speed while writing
  timing: min-jerk             # min-jerk | width (slower where the ink is wider)
  sample_step_mm: 0.5          # demo resampling step along the stroke
  phase_stop_gain: 0           # phase stopping alpha_px (1/mm^2); 0 = off

extraction:
  threshold: otsu              # otsu | adaptive (uneven light) | fixed
  fixed_threshold: 128         # gray level for fixed: darker is ink
  adaptive_window_px: 31       # adaptive threshold window (odd)
  adaptive_offset: 10          # adaptive threshold offset below the local mean (gray levels)
  max_pixels: 40000000         # largest accepted image (width x height)
  work_size_px: 256            # the cropped glyph is scaled to this size before thinning
  crop_margin_px: 8            # margin around the cropped glyph (at work size)
  speck_area_px: 12            # ink blobs smaller than this are removed (px^2 at work size)
  pinhole_area_px: 12          # holes smaller than this are filled (px^2 at work size)
  deskew: true                 # turn a glyph skewed counter-clockwise by > 2 deg upright before thinning
  spur_length_ratio: 1.2       # skeleton branches shorter than this x stroke width are pruned
  junction_merge_ratio: 1.0    # junctions closer than this x stroke width are merged (X-crossings)
  hook_ratio: 0.3              # basic strokes shorter than this x median length may be hooks
  join_distance_ratio: 1.0     # ends closer than this x stroke width coincide when joining
  join_max_turn_deg: 135       # largest turn joined into one turning stroke
  order_rules: true            # standard stroke-order rules beyond top-to-bottom, left-to-right

session:
  mode: board                  # board (DMP in board coordinates) | paper (the paper's eqs 6-9 in the base frame)
  disturbance: paper           # none | rotate | translate | paper | replay (simulated human moving the board)
  disturbance_file: null       # board poses (JSON lines) for replay
  disturbance_max_rate_deg_s: 30   # largest rotation speed of the scripted human
  disturbance_max_speed_mm_s: 50   # largest translation speed of the scripted human
  seed: 1                      # random seed of the simulation
  record_dir: runs             # session logs, reports and the log file go here
  auto_resume: true            # resume after a hold once tracking is back (false: the operator resumes)
  sim_arm_lag_ms: 8              # first-order lag of the in-process simulated arm (robot.kind: sim)
