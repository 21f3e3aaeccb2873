# Parameters of the `leader` node (the virtual leader of Ch. 3), in the dialect of
# mmr_ros.param_spec. A run's bringup writes them into DIR/params.yaml (mmr_bringup.graph).
leader:
  scenario_name:
    type: string
    default_value: ""
    description: "scenario name, shown on the status topic"
  params:
    type: string
    description: "mmr_description parameter set of the robot whose dynamic model the leader is"
    validation:
      parameter_set<>: []
  control_period:
    type: double
    description: "control period: the model advances one period per step"
    unit: s
    validation:
      gt<>: [0.0]
  duration:
    type: double
    description: "run length: the status says finished once the leader's time reaches it"
    unit: s
    validation:
      gt<>: [0.0]
  trigger:
    type: string
    default_value: clock
    description: "when the model advances: clock (on each /clock tick t_k) or timer"
    validation:
      one_of<>: [[clock, timer]]
  frame_prefix:
    type: string
    default_value: leader
    description: "child_frame_id of the odometry is <frame_prefix>/base_link"
  lookahead:
    type: int
    default_value: 1
    description: "clock trigger: also publish the state this many periods ahead (0 or 1)"
    validation:
      one_of<>: [[0, 1]]
  auto_start:
    type: bool
    default_value: true
    description: "start at once; false: hold (publish nothing) until ~/start is called"
  status_period:
    type: double
    default_value: 0.1
    description: "period of ~/status (wall time)"
    unit: s
    validation:
      gt<>: [0.0]
  q_hold:
    type: double_array
    description: "arm angles held still, lumped into the platform body of the model"
    unit: rad
    validation:
      fixed_size<>: [4]
      finite<>: []
  trajectory.start:
    type: double_array
    description: "start pose [x, y, phi] of the rest-to-rest path"
    unit: m, m, rad
    validation:
      fixed_size<>: [3]
      finite<>: []
  trajectory.end:
    type: double_array
    description: "end pose [x, y, phi]"
    unit: m, m, rad
    validation:
      fixed_size<>: [3]
      finite<>: []
  trajectory.duration:
    type: double
    description: "duration of the rest-to-rest motion"
    unit: s
    validation:
      gt<>: [0.0]
  trajectory.periods:
    type: double
    description: "sine periods along the path (0: a straight line)"
    validation:
      gt_eq<>: [0.0]
  gains.k_x:
    type: double
    default_value: 2.0
    description: "tracking gain along the path"
    unit: 1/s
    validation:
      gt<>: [0.0]
  gains.k_y:
    type: double
    default_value: 8.0
    description: "tracking gain across the path"
    unit: 1/m^2
    validation:
      gt<>: [0.0]
  gains.k_phi:
    type: double
    default_value: 4.0
    description: "heading tracking gain"
    unit: 1/m
    validation:
      gt<>: [0.0]
  gains.k_u:
    type: double
    default_value: 10.0
    description: "velocity loop gain of the computed torque"
    unit: 1/s
    validation:
      gt<>: [0.0]
