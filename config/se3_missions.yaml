# The geometric SE(3) tracking controller (controller: se3, RotorPy's SE3Control law) on the paper's drone
# (config/quadrotor.yaml, 0.468 kg) over 36 missions of the six kinds (docs/missions.md), its rotors within their
# limits and its torques on the body axes, as RotorPy flies a vehicle. The tuning varies every gain (position
# and velocity per axis, attitude P and D) from RotorPy's SE3Control defaults; its objective is each axis's ISE.
#   dronetune tune --params-file config/se3_missions.yaml --backend inprocess   (writes best_gains_se3.yaml)
#   dronetune bench missions --families se3   (held out on RotorPy with its aerodynamics on)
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
      seed: 30
      n_scenarios: 36
      profiles: [position_hold, position_step, circle, lemniscate, waypoints, takeoff_land]
      # Start near the reference, at rest or drifting a little.
      initial_altitude: [-0.2, 0.2]     # m
      initial_velocity: [-0.3, 0.3]     # m/s
      initial_attitude: [-0.05, 0.05]   # rad
      # The missions' shapes and speeds.
      step_time: [0.5, 2.0]             # s: when a step, tour or takeoff starts
      ramp_time: [2.0, 4.0]             # s: a position step's move
      position_step: [-1.5, 1.5]        # m, x y z each
      mission_speed: [1.0, 2.5]         # m/s: a circle's, a figure-eight's mean, a leg's peak
      mission_radius: [2.0, 3.5]        # m
      mission_ramp: [1.0, 3.0]          # s
      waypoints: [2, 5]
      waypoint_spread: 3.0              # m
      waypoint_height: 0.5              # m
      transit_height: [1.0, 2.5]        # m
      transit_distance: [2.0, 4.0]      # m
      vertical_speed: [0.7, 1.5]        # m/s: PX4's MPC_LAND_SPEED to MPC_TKO_SPEED
      yaw_along: [0, 1]
      # The vehicle's uncertainty, wind, sensors and latency of config/px4_x500.yaml.
      mass: [0.8, 1.2]
      inertia: [0.7, 1.3]
      drag: [0.5, 1.5]
      thrust_coefficient: [0.9, 1.1]
      torque_coefficient: [0.9, 1.1]
      motor_time_constant: [0.005, 0.02]     # s (RotorPy's Hummingbird: 0.005)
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
      measurement_delay: [1, 2]         # control steps (5-10 ms)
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
