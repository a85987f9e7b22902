# Robust tuning for a real drone (issue 10): the paper's drone with rotor limits and motor lag,
# tuned over 32 scenarios of wind, sensor noise, one step of delay and model uncertainty, PID
# with anti-windup. Layered on config/quadrotor.yaml (which holds the nominal drone). Where each
# figure comes from is said beside it; docs/robust.md explains the model.
#   dronetune tune --params-file config/robust.yaml          (through the nodes; --backend inprocess alone)
#   dronetune validate --gains results/<run>/best_gains.yaml --gains conventional \
#       --scenarios config/holdout.yaml
/**:
  ros__parameters:
    rotor_model: true
    # Hover near half throttle: thrust/weight 2, so 4 k w_max^2 = 2 m g, w_max = sqrt(m g / (2 k))
    # = 877.7 rad/s for the paper's m = 0.468 kg and Luukkonen's k = 2.98e-6 N s^2.
    rotor_speed_max: 877.7      # rad/s (8,380 rpm)
    rotor_speed_min: 100.0      # rad/s, an armed ESC's idle, about 11 % of full speed
    # Wind carries a drone whose controller holds attitude and altitude only: up to 5 m/s for 10 s
    # drifts it 40 m downwind, so position runaway is judged at 100 m instead of 50 m.
    max_distance: 100.0
    scenarios:
      seed: 10
      n_scenarios: 32
      # The mixer keeps the torques when the rotors saturate and gives up thrust, as flight stacks
      # do (PX4's mixer desaturation); clipping each rotor alone loses attitude control exactly
      # when a tilted, heavy drone asks for full thrust.
      mixer: torque_priority
      # Start: the paper's disturbance (-0.7 rad on every axis, 1 m below) inside the ranges.
      initial_attitude: [-0.7, 0.7]     # rad, phi theta psi each
      initial_altitude: [-1.0, 1.0]     # m from the setpoint
      initial_rate: [-0.5, 0.5]         # rad/s
      # Missions, cycled over the scenarios: recovery in hover, altitude and yaw steps, doublets.
      profiles: [hover, altitude_step, yaw_step, roll_doublet, pitch_doublet]
      step_time: [2.0, 5.0]             # s
      ramp_time: [0.0, 0.5]             # s
      altitude_step: [-1.0, 1.0]        # m
      yaw_step: [-0.8, 0.8]             # rad
      doublet_amplitude: [0.1, 0.3]     # rad
      doublet_width: [0.5, 1.0]         # s
      # Model uncertainty, factors on the nominal values (the issue's: mass +-20 %, inertia +-30 %);
      # drag is a rough estimate in the paper's table (+-50 %); propeller thrust and drag torque
      # coefficients move +-10 % with air density, battery sag and propeller wear.
      mass: [0.8, 1.2]
      inertia: [0.7, 1.3]
      drag: [0.5, 1.5]
      thrust_coefficient: [0.9, 1.1]
      torque_coefficient: [0.9, 1.1]
      # Motor lag: RotorS / PX4 SITL motor model time constants, 0.0125 s up and 0.025 s down.
      motor_time_constant: [0.0125, 0.025]   # s
      # Wind to 5 m/s (the issue's) from any direction; Dryden turbulence up to 'light' (W20 =
      # 15 kt = 7.7 m/s, MIL-F-8785C) at 10 m; up to two 1-cos gusts of 0.5-3 m/s (CS-25.341 shape).
      wind_speed: [0.0, 5.0]            # m/s
      wind_vertical: [-0.5, 0.5]        # m/s
      turbulence: [0.0, 7.7]            # W20, m/s
      turbulence_altitude: 10.0         # m
      gusts: [0, 2]
      gust_amplitude: [0.5, 3.0]        # m/s
      gust_duration: [0.5, 2.0]         # s
      # IMU/barometer grade: attitude estimate 0.01 rad (0.6 deg) and rates 0.02 rad/s (1.1 deg/s,
      # vibration rather than the gyro's own 0.004 deg/s/sqrt(Hz) noise density); barometer
      # 0.1 m RMS (MS5611 at its highest oversampling), vertical speed 0.1 m/s; biases from
      # accelerometer misalignment (0.6 deg), residual gyro offset and barometer drift.
      noise_attitude: 0.01              # rad
      noise_rate: 0.02                  # rad/s
      noise_altitude: 0.1               # m
      noise_vertical_speed: 0.1         # m/s
      bias_attitude: [-0.01, 0.01]      # rad
      bias_rate: [-0.005, 0.005]        # rad/s
      bias_altitude: [-0.1, 0.1]        # m
      bias_vertical_speed: [-0.02, 0.02]   # m/s
      # One step of delay (10 ms: estimator and bus latency), as the issue asks.
      measurement_delay: 1              # control steps
      actuation_delay: 0
      # Success: no divergence, |error| within the envelope all along (the start and a step add
      # up to 1 rad and 2 m) and within the band over the final 2 s (light turbulence moves a
      # hovering drone by tens of centimetres: its vertical gusts reach sigma_w = 0.77 m/s).
      success:
        envelope: [1.2, 1.2, 3.2, 2.5]  # rad, rad, rad, m
        band: [0.1, 0.1, 0.1, 0.5]      # rad, rad, rad, m
        final_window: 2.0               # s
/**/optimiser:
  ros__parameters:
    algorithm: aggregate_bbo
    population_size: 50
    iterations: 30
    elites: 2
    emigration: linear
    mutation_probability: 0.01
    seed: 1
    tune_integral: true         # 12 gains: the 8 PD gains and ki_phi ki_theta ki_psi ki_z
    integral_limit: [1.0, 1.0, 1.0, 4.0]   # anti-windup: |ki * integral| at most this (rad/s^2, m/s^2)
    integral_gate: [0.5, 0.5, 0.5, 0.2]    # and integrate only while the axis's rate is below (rad/s, m/s)
    objective: iae              # the paper's per-axis time-averaged |error|
    aggregate: cvar             # mean of the worst quarter of the scenarios, per axis
    cvar_alpha: 0.25
    initial_gains: [6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5, 0.0, 0.0, 0.0, 0.0]   # conventional
    lower_bounds: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    upper_bounds: [20.0, 10.0, 10.0, 10.0, 10.0, 10.0, 3.0, 3.0, 5.0, 5.0, 5.0, 3.0]
    selection: weighted         # the aggregation's own criterion: the lowest weighted cost
    output_dir: results
    run_id: robust_aggregate_bbo_seed1
