# Held-out validation set for config/ardupilot_x500.yaml: the same vehicle and controller, 1,000 scenarios with
# another seed and every range wider by a quarter (as config/holdout.yaml widens config/robust.yaml's), the
# latency one step longer at most (and, as there, no white noise on the vertical speed). The gains are never
# tuned on these.
#   dronetune validate --params-file config/ardupilot_x500_holdout.yaml --gains default --gains frame \
#       --gains results/aggregate_bbo_seed1/best_gains.parm
/**:
  ros__parameters:
    vehicle: x500
    controller: ardupilot
    rotor_model: true
    torque_input: body
    dt: 0.0025                 # s: ArduCopter's 400 Hz main loop (SCHED_LOOP_RATE)
    duration: 10.0             # s
    max_distance: 100.0        # m
    scenarios:
      seed: 20260101
      n_scenarios: 1000
      initial_attitude: [-0.875, 0.875] # rad (tuning: 0.7)
      initial_altitude: [-1.25, 1.25]   # m (tuning: 1.0)
      initial_rate: [-0.625, 0.625]     # rad/s (tuning: 0.5)
      profiles: [hover, altitude_step, yaw_step, roll_doublet, pitch_doublet]
      step_time: [1.625, 5.375]         # s (tuning: 2-5)
      ramp_time: [0.0, 0.625]           # s
      altitude_step: [-1.25, 1.25]      # m
      yaw_step: [-1.0, 1.0]             # rad
      doublet_amplitude: [0.075, 0.325] # rad (tuning: 0.1-0.3)
      doublet_width: [0.4375, 1.0625]   # s (tuning: 0.5-1.0)
      mass: [0.75, 1.25]                # factors (tuning: +-20 %, +-30 %, +-50 %, +-10 %)
      inertia: [0.625, 1.375]
      drag: [0.375, 1.625]
      thrust_coefficient: [0.875, 1.125]
      torque_coefficient: [0.875, 1.125]
      motor_time_constant: [0.0109375, 0.0265625]   # s (tuning: 0.0125-0.025)
      wind_speed: [0.0, 6.25]           # m/s (tuning: 5)
      wind_vertical: [-0.625, 0.625]    # m/s
      turbulence: [0.0, 9.625]          # W20, m/s (tuning: 7.7)
      turbulence_altitude: 10.0         # m
      gusts: [0, 3]                     # (tuning: 0-2)
      gust_amplitude: [0.1875, 3.3125]  # m/s (tuning: 0.5-3)
      gust_duration: [0.3125, 2.1875]   # s (tuning: 0.5-2)
      noise_attitude: 0.0125            # rad (tuning: 0.01)
      noise_rate: 0.025                 # rad/s (tuning: 0.02)
      noise_altitude: 0.125             # m (tuning: 0.1)
      noise_vertical_speed: 0.0         # m/s (as the tuning set, config/ardupilot_x500.yaml)
      bias_attitude: [-0.0125, 0.0125]  # rad
      bias_rate: [-0.00625, 0.00625]    # rad/s
      bias_altitude: [-0.125, 0.125]    # m
      bias_vertical_speed: [-0.025, 0.025]   # m/s
      measurement_delay: [2, 4]         # control steps (tuning: 2-3)
      actuation_delay: [0, 1]           # control steps (tuning: 0)
      success:                          # the same as config/ardupilot_x500.yaml
        envelope: [1.2, 1.2, 3.2, 2.5]  # rad, rad, rad, m
        band: [0.1, 0.1, 0.1, 0.5]      # rad, rad, rad, m
        final_window: 2.0               # s
