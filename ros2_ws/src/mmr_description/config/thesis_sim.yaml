# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Parameter set `thesis_sim`: the simulated MMR of thesis Tables 5.1 and 7.1 (identical in both).
# Every number is in SI units (m, kg, kg*m^2, rad, rad/s, N*m). Where a number is not printed in
# the tables it is marked ASSUMED and justified in docs/models.md.
name: thesis_sim
platform:
  mass: 6.0                      # Table 5.1/7.1: m_v = 6 kg
  # Table: "d = 1 m" read as the distance from the driven-wheel axle to the platform's centre of
  # gravity (the meaning of d in Ch. 3, line "d is the distance between the front and the centre
  # of gravity"); the CoM is behind the front axle so the robot rests on wheels + casters.
  com: [-1.0, 0.0, 0.5]
  # Table: I = 19 kg*m^2 is the yaw inertia (izz). ixx, iyy ASSUMED 10 kg*m^2 each so that the
  # triangle inequality izz <= ixx + iyy holds (19 <= 20).
  inertia: [10.0, 10.0, 19.0]
  box_size: [2.8, 1.8, 0.4]      # ASSUMED chassis box (collision/visual), slung between the wheels
  box_center: [-1.0, 0.0, 0.5]
  arm_mount: [-1.0, 0.0, 0.7]    # joint_1 on the deck top, above the CoM (offset d from the axle)
wheel:
  radius: 1.0                    # Table 5.1/7.1: r = 1 m
  # ASSUMED b = L/2 of (3.2): track 2 m (not in the tables). 0.5 m let a driven wheel leave the
  # ground where the arm reaches to the side (ch4_sim: 4 s at 0 N, docs/models.md); 1.0 m keeps
  # every wheel of every shipped thesis_sim scenario loaded.
  half_track: 1.0
  width: 0.1                     # ASSUMED
  mass: 1.0                      # ASSUMED (not in the tables)
  inertia: [0.2508333333, 0.2508333333, 0.5]  # solid disc m(3r^2+w^2)/12, m r^2/2 (axle = z)
  effort: 1000.0                 # generous: the thesis simulation has no actuator limits
  velocity: 20.0
caster:
  # Passive rear wheels modelled as frictionless spheres on base_link (ball casters).
  radius: 0.3
  positions: [[-2.0, 0.8], [-2.0, -0.8]]
arm:
  # Table 5.1/7.1: L_{1,2} = 1 m, L_{3,4} = 0.5 m; m_{1..4} = 1 kg; I_{1..4} = 1 kg*m^2, read as
  # the principal inertia about every axis through the link's CoM (valid: 1 <= 1 + 1).
  lengths: [1.0, 1.0, 0.5, 0.5]
  section: [0.1, 0.1]            # visual cross-section of every link
  masses: [1.0, 1.0, 1.0, 1.0]
  inertias: [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]
  # The thesis simulation states no joint limits. The waist (joint_1) turns a full turn either
  # way: it starts near +-pi wherever a platform backs along its hand's travel with the object
  # beside it, and a +-pi stop there was what made an object's yaw diverge in one sign
  # (docs/control.md); the pitch joints keep +-pi (the arm folding into itself).
  lower: [-6.28318531, -3.14159265, -3.14159265, -3.14159265]
  upper: [6.28318531, 3.14159265, 3.14159265, 3.14159265]
  effort: [1000.0, 1000.0, 1000.0, 1000.0]   # generous (see wheel.effort)
  velocity: [10.0, 10.0, 10.0, 10.0]
object:
  mass: 1.0                      # Table 5.1/7.1: m_o = 1 kg
  inertia: [1.0, 1.0, 1.0]       # Table 5.1/7.1: I_o = 1 kg*m^2 about every principal axis
  size: [1.0, 1.0, 0.2]          # ASSUMED box; grasped on its +-y faces
