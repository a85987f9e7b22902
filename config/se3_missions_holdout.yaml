# Held-out missions for config/se3_missions.yaml: the same drone and controller, 48 missions with another seed,
# the missions' speeds and sizes and the wind wider by a quarter. Few, because ``dronetune bench missions`` flies
# them on RotorPy (its rigid body, rotors and aerodynamics, some five times faster than real time per drone),
# four times: RotorPy's SE3Control and this family's law, each with RotorPy's gains and the tuned ones.
/**:
  ros__parameters:
    controller: se3
    rotor_model: true
    torque_input: body
    dt: 0.005                  # s, 200 Hz
    duration: 10.0             # s
    initial_position: [0.0, 0.0, 0.0]   # m: a mission starts at rest where its reference does
    initial_attitude: [0.0, 0.0, 0.0]   # rad
    reference: [0.0, 0.0, 0.0, 0.0]     # phi_d theta_d psi_d z_d: the start yaw and altitude
    max_distance: 20.0         # m from the reference: beyond it the drone has left its mission
    scenarios:
      seed: 20261225
      n_scenarios: 48
      profiles: [position_hold, position_step, circle, lemniscate, waypoints, takeoff_land]
      # Start near the reference, at rest or drifting a little.
      initial_altitude: [-0.2, 0.2]     # m
      initial_velocity: [-0.3, 0.3]     # m/s
      initial_attitude: [-0.05, 0.05]   # rad
      # The missions' shapes and speeds.
      step_time: [0.5, 2.0]             # s: when a step, tour or takeoff starts
      ramp_time: [2.0, 4.0]             # s: a position step's move
      position_step: [-1.9, 1.9]        # m, x y z each
      mission_speed: [0.8, 2.7]         # m/s: a circle's, a figure-eight's mean, a leg's peak
      mission_radius: [1.8, 3.7]        # m
      mission_ramp: [1.0, 3.0]          # s
      waypoints: [2, 5]
      waypoint_spread: 3.0              # m
      waypoint_height: 0.5              # m
      transit_height: [1.0, 2.5]        # m
      transit_distance: [1.75, 4.25]    # m
      vertical_speed: [0.7, 1.5]        # m/s: PX4's MPC_LAND_SPEED to MPC_TKO_SPEED
      yaw_along: [0, 1]
      # The vehicle's uncertainty, wind, sensors and latency of config/px4_x500.yaml.
      mass: [0.8, 1.2]
      inertia: [0.7, 1.3]
      drag: [0.5, 1.5]
      thrust_coefficient: [0.9, 1.1]
      torque_coefficient: [0.9, 1.1]
      motor_time_constant: [0.005, 0.02]     # s (RotorPy's Hummingbird: 0.005)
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
      measurement_delay: [1, 2]         # control steps (5-10 ms)
      actuation_delay: 0
      success:
        envelope: [2.0, 2.0, 1.0, 1.5]  # along-track, cross-track m, yaw rad, altitude m, all along
        band: [1.0, 1.0, 0.5, 1.0]      # the same over the last second
        final_window: 1.0               # s
