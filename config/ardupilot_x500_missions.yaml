# ArduCopter's position controller (controller: ardupilot, AC_PosControl's horizontal and vertical loops) on the
# Holybro X500 over the 36 missions config/px4_x500_missions.yaml draws for PX4, so the two stacks meet the
# same missions and disturbances; ArduCopter's 400 Hz main loop and config/ardupilot_x500.yaml's latency
# (2-3 steps) and vertical-speed noise (bias only: its acceleration loop differences the estimate). The tuning
# varies the position, velocity and acceleration loops and the yaw's angle and rate loops (ArduPilot's default
# yaw lagged a heading turning at 45 deg/s by up to 1.2 rad: 24 % of the held-out figure-eights with the yaw
# along the path failed on it, docs/missions.md), with config/ardupilot_x500.yaml's margin floors. Its
# objective is each axis's ISE (along-track, cross-track, yaw, altitude).
#   dronetune tune --params-file config/ardupilot_x500_missions.yaml --backend inprocess   (writes best_gains.parm)
#   dronetune validate --params-file config/ardupilot_x500_missions_holdout.yaml --gains default \
#       --gains results/aggregate_bbo_seed1/best_gains.parm
#   dronetune bench missions --families ardupilot
/**:
  ros__parameters:
    vehicle: x500
    controller: ardupilot
    rotor_model: true
    torque_input: body
    dt: 0.0025                 # s, ArduCopter's 400 Hz main loop (config/ardupilot_x500.yaml)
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
      noise_vertical_speed: 0.0         # m/s (config/ardupilot_x500.yaml)
      bias_attitude: [-0.01, 0.01]      # rad
      bias_rate: [-0.005, 0.005]        # rad/s
      bias_altitude: [-0.1, 0.1]        # m
      bias_vertical_speed: [-0.02, 0.02]   # m/s
      measurement_delay: [2, 3]         # control steps (5-7.5 ms, config/ardupilot_x500.yaml)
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
    # With the attitude shaping too (input time constant, roll and pitch angle P and acceleration limits): the
    # figure-eights' turns lagged behind them (docs/missions.md).
    tuned: [PSC_POSXY_P, PSC_VELXY_P, PSC_VELXY_I, PSC_VELXY_D, PSC_POSZ_P, PSC_VELZ_P, PSC_ACCZ_P, PSC_ACCZ_I,
            ATC_ANG_YAW_P, ATC_RAT_YAW_P, ATC_RAT_YAW_I, ATC_INPUT_TC, ATC_ANG_RLL_P, ATC_ANG_PIT_P, ATC_ACCEL_R_MAX,
            ATC_ACCEL_P_MAX]
    # Every loop's margins at one step beyond the set's worst latency at least these (config/ardupilot_x500.yaml).
    min_phase_margin: 45.0           # deg
    min_gain_margin: 6.0             # dB
    margin_delay_steps: 4
