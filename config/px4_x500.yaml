# PX4's cascade (dronetune simulate --controller px4) on the Holybro X500 as PX4's gz model defines it
# (dronetune_ros/vehicles/presets/x500.yaml). PX4 allocates normalised commands across the rotors' speed
# range, so the rotor model is on, and its torques act on the body axes. The control step is the gz
# x500's IMU period, 250 Hz, the rate at which PX4's SITL runs its rate loop (docs/flight_stacks.md).
/**:
  ros__parameters:
    vehicle: x500
    rotor_model: true
    torque_input: body
    dt: 0.004                  # s
    duration: 10.0             # s
