# Held-out missions for config/px4_x500_missions.yaml: the same vehicle and controller, 600 missions with
# another seed, the missions' speeds and sizes and the wind wider by a quarter (as config/px4_x500_holdout.yaml
# widens its tuning set's). The vehicle's uncertainty and the latency stay the tuning set's: with a third step of
# latency PX4's default inner loops lose 14 % of these missions (84 of 600 diverged, measured), which no gain of
# the outer loops tuned here can mend; config/px4_x500_holdout.yaml holds the inner loops out. The gains are
# never tuned on these.
#   dronetune validate --params-file config/px4_x500_missions_holdout.yaml --gains default \
#       --gains results/aggregate_bbo_seed1/best_gains.params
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
      seed: 20261224
      n_scenarios: 600
      profiles: [position_hold, position_step, circle, lemniscate, waypoints, takeoff_land]
      # Start near the reference, at rest or drifting a little.
      initial_altitude: [-0.25, 0.25]   # m
      initial_velocity: [-0.375, 0.375] # m/s
      initial_attitude: [-0.0625, 0.0625]   # rad
      # The missions' shapes and speeds.
      step_time: [0.5, 2.0]             # s: when a step, tour or takeoff starts
      ramp_time: [2.75, 5.25]           # s: a position step's move
      position_step: [-2.5, 2.5]        # m, x y z each
      mission_speed: [0.8, 2.7]         # m/s: a circle's, a figure-eight's mean, a leg's peak
      mission_radius: [2.3, 4.2]        # m
      mission_ramp: [0.75, 3.0]         # s
      waypoints: [2, 6]
      waypoint_spread: 3.75             # m
      waypoint_height: 0.625            # m
      transit_height: [0.75, 3.0]       # m
      transit_distance: [2.5, 7.5]      # m
      vertical_speed: [0.6, 1.7]        # m/s
      yaw_along: [0, 1]
      # The vehicle, wind, sensors and latency of config/px4_x500.yaml.
      mass: [0.8, 1.2]
      inertia: [0.7, 1.3]
      drag: [0.5, 1.5]
      thrust_coefficient: [0.9, 1.1]
      torque_coefficient: [0.9, 1.1]
      motor_time_constant: [0.0125, 0.025]   # s
      wind_speed: [0.0, 6.25]           # m/s
      wind_vertical: [-0.625, 0.625]    # m/s
      turbulence: [0.0, 9.625]          # W20, m/s
      turbulence_altitude: 10.0         # m
      gusts: [0, 2]
      gust_amplitude: [0.5, 3.75]       # m/s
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
