# Parameters of the `follower` node (one robot of the Ch. 3 formation), in the dialect of
# mmr_ros.param_spec. A run's bringup writes them into DIR/params.yaml (mmr_bringup.graph).
follower:
  robot:
    type: string
    default_value: ""
    description: "robot name, e.g. mmr1 (empty: the node's namespace)"
  params:
    type: string
    description: "mmr_description parameter set of the robot model"
    validation:
      parameter_set<>: []
  control_period:
    type: double
    description: "control period: the law runs once per period"
    unit: s
    validation:
      gt<>: [0.0]
  trigger:
    type: string
    default_value: lockstep
    description: "when the law runs: lockstep (on the inputs stamped k*period) or timer"
    validation:
      one_of<>: [[lockstep, timer]]
  leader_topic:
    type: string
    default_value: /leader/odom
    description: "the leader's odometry topic"
  ranges:
    type: double_array
    description: "formation ranges (3.24) per phase, [l_min, l_max, psi_min, psi_max] each"
    unit: m, m, rad, rad
    validation:
      not_empty<>: []
      size_multiple<>: [4]
      finite<>: []
  switch_x:
    type: double_array
    default_value: []
    description: "leader x where phase j ends (one fewer than the phases)"
    unit: m
    validation:
      finite<>: []
  formation.d:
    type: double
    description: "controlled-point offset d of (3.16)"
    unit: m
    validation:
      gt<>: [0.0]
  formation.p:
    type: int
    description: "order p of the bump function (3.20)"
    validation:
      gt_eq<>: [1]
  formation.K_lf:
    type: double_array
    description: "diagonal of K_lf of (3.26)"
    unit: m/s, rad/s
    validation:
      fixed_size<>: [2]
      gt<>: [0.0]
  formation.rate_limit:
    type: double_array
    description: "saturation of the desired formation rate of (3.26)"
    unit: m/s, rad/s
    validation:
      fixed_size<>: [2]
      gt<>: [0.0]
  formation.v_max:
    type: double
    description: "follower speed limit"
    unit: m/s
    validation:
      gt<>: [0.0]
  formation.w_max:
    type: double
    description: "follower yaw-rate limit"
    unit: rad/s
    validation:
      gt<>: [0.0]
  formation.l_eps:
    type: double
    description: "smallest l used in the inverse of F and in H"
    unit: m
    validation:
      gt<>: [0.0]
  formation.accel_limit:
    type: double_array
    description: "slew limits of the commanded u_f"
    unit: m/s^2, rad/s^2
    validation:
      fixed_size<>: [2]
      gt<>: [0.0]
  platform.K_o:
    type: double
    description: "platform twist-error gain K_of of (3.35)"
    unit: N/(m/s)
    validation:
      gt_eq<>: [0.0]
  platform.K_w:
    type: double
    description: "wheel twist-error gain K_fw of (3.35)"
    unit: N.m/(rad/s)
    validation:
      gt_eq<>: [0.0]
  platform.K_a:
    type: double
    description: "actuator gain K_af of (3.37)"
    unit: N.m/(rad/s)
    validation:
      gt_eq<>: [0.0]
  platform.rho_o:
    type: double
    description: "platform adaptation gain rho_of"
    validation:
      gt_eq<>: [0.0]
  platform.rho_w:
    type: double
    description: "wheel adaptation gain rho_afw"
    validation:
      gt_eq<>: [0.0]
  platform.rho_a:
    type: double
    description: "actuator adaptation gain rho_afw"
    validation:
      gt_eq<>: [0.0]
  platform.lambda_f:
    type: double
    description: "lambda_f of (3.34)"
    unit: 1/s
    validation:
      gt_eq<>: [0.0]
  platform.e_max:
    type: double
    description: "clamp of the wheel position error q_d - q"
    unit: rad
    validation:
      gt<>: [0.0]
  platform.theta_bound:
    type: double
    description: "projection box of the estimates, a fraction of their initial values"
    validation:
      gt_eq<>: [0.0]
  platform.theta_floor:
    type: double
    description: "smallest half-width of the projection box"
    validation:
      gt_eq<>: [0.0]
  platform.tau_max:
    type: double
    description: "wheel torque bound"
    unit: N.m
    validation:
      gt<>: [0.0]
  platform.theta_scale:
    type: double
    description: "initial estimates as a fraction of the URDF values"
    validation:
      gt<>: [0.0]
  arm.q_hold:
    type: double_array
    description: "arm angles held still by the joint PD"
    unit: rad
    validation:
      fixed_size<>: [4]
      finite<>: []
  arm.bandwidth:
    type: double
    description: "bandwidth of the joint PD, critically damped on each joint's inertia"
    unit: rad/s
    validation:
      gt<>: [0.0]
