# Parameters of the `coordinator` node (the object level), in the dialect of mmr_ros.param_spec.
# A run's bringup writes them into DIR/params.yaml; `ros2 param dump /coordinator` shows them.
# The law's gains are declared as gains.<name> (as the controller's): not listed here.
coordinator:
  law:
    type: string
    description: "control law (docs/laws.md)"
    validation:
      law<>: []
  params:
    type: string
    description: "mmr_description parameter set (the nominal object model)"
    validation:
      parameter_set<>: []
  control_period:
    type: double
    description: "control period: the object level runs once per period"
    unit: s
    validation:
      gt<>: [0.0]
  duration:
    type: double
    description: "run length: the trajectory runs this long, then the final pose is held"
    unit: s
    validation:
      gt<>: [0.0]
  robots:
    type: string_array
    description: "the robots of the team, in order (namespaces /<robot>)"
    validation:
      not_empty<>: []
  grasps:
    type: double_array
    description: "grasp frame of each robot in the object frame, 6 per robot: x y z [m] roll pitch yaw [rad]"
    validation:
      size_multiple<>: [6]
      finite<>: []
  trajectory.type:
    type: string
    description: "object trajectory type (docs/scenarios.md)"
    validation:
      one_of<>: [[point_to_point, sinusoid_y, velocity_ch7]]
  trajectory.start:
    type: double_array
    description: "object start x y z [m] yaw [rad]"
    validation:
      fixed_size<>: [4]
      finite<>: []
  trajectory.goal:
    type: double_array
    required: false
    description: "object goal x y z [m] yaw [rad] (point_to_point, sinusoid_y)"
    validation:
      fixed_size<>: [4]
      finite<>: []
  trajectory.duration:
    type: double
    description: "trajectory duration"
    unit: s
    validation:
      gt<>: [0.0]
  trajectory.amplitude:
    type: double
    required: false
    description: "sinusoid_y: amplitude along y"
    unit: m
  trajectory.periods:
    type: double
    required: false
    description: "sinusoid_y: number of periods"
  trajectory.scale:
    type: double
    required: false
    description: "velocity_ch7: velocity scale"
  trajectory.yaw_scale:
    type: double
    required: false
    description: "velocity_ch7: yaw-rate scale"
  trajectory.ramp:
    type: double
    required: false
    description: "velocity_ch7: start ramp"
    unit: s
  internal_force.lambda_d:
    type: double_array
    default_value: []
    read_only: false
    description: "internal-force reference: 3 numbers (squeeze along the grasp line) or 6(N-1) (5.8)/(7.10); empty: zero"
    unit: N
    validation:
      finite<>: []
  internal_force.enabled:
    type: bool
    default_value: true
    description: "false: the law's internal-force control is off (Fig. 5.13a); the reference is still published"
  wrench_source:
    type: string
    default_value: measured
    description: "contact wrenches from /<robot>/ee_wrench (measured) or /<robot>/ee_wrench_estimate (observer)"
    validation:
      one_of<>: [[measured, observer]]
  divergence.position:
    type: double
    default_value: 0.5
    description: "divergence guard: the object's position error beyond this for divergence.periods periods in a row (or a non-finite pose) triggers the emergency stop and fails the run (docs/safety.md)"
    unit: m
    validation:
      gt<>: [0.0]
      finite<>: []
  divergence.orientation:
    type: double
    default_value: 0.5
    description: "divergence guard: the same for the object's orientation error (the angle between desired and measured frames)"
    unit: rad
    validation:
      gt<>: [0.0]
      finite<>: []
  divergence.periods:
    type: int
    default_value: 3
    description: "divergence guard: control periods in a row beyond a bound before it trips"
    validation:
      bounds<>: [1, 1000000]
  trigger:
    type: string
    default_value: lockstep
    description: "when the object level runs: lockstep (on the inputs stamped k*period) or timer"
    validation:
      one_of<>: [[lockstep, timer]]
  auto_start:
    type: bool
    default_value: true
    description: "start the trajectory as soon as every robot is up (false: wait for ~/start)"
  shutdown_when_finished:
    type: bool
    default_value: false
    description: "end the node (exit 0) once the trajectory is over and /coordinator/status said finished three times: the launch file's end of the run (its OnProcessExit)"
  status_period:
    type: double
    default_value: 0.1
    description: "wall time between /coordinator/status messages"
    unit: s
    validation:
      gt<>: [0.0]
  scenario_name:
    type: string
    default_value: ""
    description: "name of the scenario the run was resolved from (shown on /coordinator/status)"
