# A robot config file for the simulated 4-module pick-and-place arm, in the format of
# HEBI's arm kits (hebi.config.load_config); paths are relative to this file.
version: 1.1
families: ["SEA-Arm"]
names: ["SA01", "SA02", "SA03", "SA04"]
hrdf: "../../../../urdf/sea_suction_arm_4.hrdf"

feedback_frequency: 100 # [Hz]
command_lifetime: 0.25 # [s]

plugins:
  - type: GravityCompensationEffort
    name: gravComp
    enabled: true
    ramp_time: 0.5

  - type: DynamicsCompensationEffort
    name: dynamicsComp
    enabled: true
    ramp_time: 0.5

user_data:
  home_position: [0.0, 0.6, -1.2, -0.9] # [rad]
  travel_time: 1.5 # [s]
  suction_family: "SEA-Arm-IO"
  suction_name: "Suction"
