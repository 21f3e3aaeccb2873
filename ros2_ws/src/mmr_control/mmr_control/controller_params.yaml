# Parameters of the `controller` node (one robot's law), in the dialect of mmr_ros.param_spec.
# A run's bringup writes them into DIR/params.yaml; `ros2 param dump /mmr1/controller` shows them.
# The law's gains are declared as gains.<name> from the law's gain list (config/gains.yaml) and
# its tunable names (mmr_control.laws.REGISTRY): not listed here.
controller:
  robot:
    type: string
    default_value: ""
    description: "robot name, e.g. mmr1 (empty: the node's namespace)"
  law:
    type: string
    description: "control law (docs/laws.md)"
    validation:
      law<>: []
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
  wrench_source:
    type: string
    default_value: measured
    description: "contact wrench the recorded wrench error uses: measured (ee_wrench) or observer"
    validation:
      one_of<>: [[measured, observer]]
  observer.bandwidth:
    type: double
    default_value: 50.0
    description: "force observer gain K_I"
    unit: 1/s
    validation:
      gt<>: [0.0]
  observer.model:
    type: string
    default_value: nominal
    description: "force observer model: nominal (the URDF) or truth (the sim's scales applied)"
    validation:
      one_of<>: [[nominal, truth]]
  observer.mass_scale:
    type: double_array
    default_value: []
    description: "truth model: mass scale per link, mmr_description LINKS order (empty: 1)"
    validation:
      gt<>: [0.0]
  observer.inertia_scale:
    type: double_array
    default_value: []
    description: "truth model: inertia scale per link, mmr_description LINKS order (empty: 1)"
    validation:
      gt<>: [0.0]
