# PX4's position controller (controller: px4, its outer loops) on the Holybro X500 over 36 missions of six
# kinds (docs/missions.md): position hold in wind, position steps, circles, figure-eights, minimum-snap
# waypoint tours and takeoff-transit-land, with config/px4_x500.yaml's uncertain vehicle, wind, sensors and
# latency. The tuning varies the position and velocity loops and the roll and pitch loops under them (rate P
# and D, attitude P) with config/px4_x500.yaml's margin floors: tuning the outer loops alone left PX4's
# default rate loops (35.9 deg of phase margin at 2 steps of latency) to lose 5 of 600 held-out missions to a
# pitch oscillation that saturated the rotors and let the drone sink (docs/missions.md). The objective is
# each axis's ISE (along-track, cross-track, yaw, altitude): the mean cost is the mean square position error
# plus the yaw's.
#   dronetune tune --params-file config/px4_x500_missions.yaml --backend inprocess
#   dronetune validate --params-file config/px4_x500_missions_holdout.yaml --gains default \
#       --gains results/aggregate_bbo_seed1/best_gains.params
#   dronetune bench missions        (tunes, then judges on the held-out missions)
/**:
  ros__parameters:
    vehicle: x500
    controller: px4
    rotor_model: true
    torque_input: body
    dt: 0.004                  # s, the gz x500's IMU period (config/px4_x500.yaml)
    duration: 14.0             # s
    initial_position: [0.0, 0.0, 0.0]   # m: a mission starts at rest where its reference does
    initial_attitude: [0.0, 0.0, 0.0]   # rad
    reference: [0.0, 0.0, 0.0, 0.0]     # phi_d theta_d psi_d z_d: the start yaw and altitude
    max_distance: 20.0         # m from the reference: beyond it the drone has left its mission
    scenarios:
      seed: 30
      n_scenarios: 36
      profiles: [position_hold, position_step, circle, lemniscate, waypoints, takeoff_land]
      # Start near the reference, at rest or drifting a little.
      initial_altitude: [-0.2, 0.2]     # m
      initial_velocity: [-0.3, 0.3]     # m/s
      initial_attitude: [-0.05, 0.05]   # rad
      # The missions' shapes and speeds.
      step_time: [0.5, 2.0]             # s: when a step, tour or takeoff starts
      ramp_time: [3.0, 5.0]             # s: a position step's move (a peak climb of 1.5 m/s at most)
      position_step: [-2.0, 2.0]        # m, x y z each
      mission_speed: [1.0, 2.5]         # m/s: a circle's, a figure-eight's mean, a leg's peak
      mission_radius: [2.5, 4.0]        # m
      mission_ramp: [1.0, 3.0]          # s
      waypoints: [2, 5]
      waypoint_spread: 3.0              # m
      waypoint_height: 0.5              # m
      transit_height: [1.0, 2.5]        # m
      transit_distance: [3.0, 6.0]      # m
      vertical_speed: [0.7, 1.5]        # m/s: PX4's MPC_LAND_SPEED to MPC_TKO_SPEED
      yaw_along: [0, 1]
      # The vehicle, wind, sensors and latency of config/px4_x500.yaml.
      mass: [0.8, 1.2]
      inertia: [0.7, 1.3]
      drag: [0.5, 1.5]
      thrust_coefficient: [0.9, 1.1]
      torque_coefficient: [0.9, 1.1]
      motor_time_constant: [0.0125, 0.025]   # s
      wind_speed: [0.0, 5.0]            # m/s
      wind_vertical: [-0.5, 0.5]        # m/s
      turbulence: [0.0, 7.7]            # W20, m/s
      turbulence_altitude: 10.0         # m
      gusts: [0, 2]
      gust_amplitude: [0.5, 3.0]        # m/s
      gust_duration: [0.5, 2.0]         # s
      noise_attitude: 0.01              # rad
      noise_rate: 0.02                  # rad/s
      noise_altitude: 0.1               # m
      noise_vertical_speed: 0.1         # m/s
      bias_attitude: [-0.01, 0.01]      # rad
      bias_rate: [-0.005, 0.005]        # rad/s
      bias_altitude: [-0.1, 0.1]        # m
      bias_vertical_speed: [-0.02, 0.02]   # m/s
      measurement_delay: [1, 2]         # control steps
      actuation_delay: 0
      success:
        envelope: [2.0, 2.0, 1.0, 1.5]  # along-track, cross-track m, yaw rad, altitude m, all along
        band: [1.0, 1.0, 0.5, 1.0]      # the same over the last second
        final_window: 1.0               # s
/**/optimiser:
  ros__parameters:
    # 600 candidates x 36 missions; the one of least cost (the mean ISE summed over the axes) is chosen.
    population_size: 30
    iterations: 20
    objective: ise
    selection: weighted
    tuned: [MPC_XY_P, MPC_XY_VEL_P_ACC, MPC_XY_VEL_I_ACC, MPC_XY_VEL_D_ACC, MPC_Z_P, MPC_Z_VEL_P_ACC,
            MPC_Z_VEL_I_ACC, MPC_Z_VEL_D_ACC, MC_ROLLRATE_P, MC_ROLLRATE_D, MC_PITCHRATE_P, MC_PITCHRATE_D,
            MC_ROLL_P, MC_PITCH_P]
    # Every loop's margins at the set's worst latency plus one step at least these (as config/px4_x500.yaml).
    min_phase_margin: 45.0           # deg
    min_gain_margin: 6.0             # dB
    margin_delay_steps: 3
