# Holybro X500 V2 as PX4's gz model defines it: PX4-gazebo-models (github.com/PX4/PX4-gazebo-models),
# models/x500_base/model.sdf (mass, inertia, rotor poses, commit 008216e) and models/x500/model.sdf (the
# MulticopterMotorModel plugins: turningDirection, motorConstant, momentConstant, timeConstantUp/Down,
# maxRotVelocity, commit 0f0e45d). SDF is FLU, as this file. PX4's SITL commands up to 1000 rad/s
# (airframe 4001_gz_x500: SIM_GZ_EC_MAX 1000, SIM_GZ_EC_MIN 150, MPC_THR_HOVER 0.60).
name: x500
mass: 2.0                            # kg, x500_base <mass>
inertia: [0.02166666666666667, 0.02166666666666667, 0.04000000000000001]   # kg m^2, x500_base <inertia>
drag: [0.2443, 0.2443, 0.0]          # kg/s, the gz rotors' drag linearised at hover: 4 rotorDragCoefficient
                                     # 8.06428e-05 x 757.5 rad/s, in the rotor plane only (the gz model has no body drag)
thrust_coefficient: 8.54858e-06      # N s^2, motorConstant
torque_coefficient: 1.3677728e-07    # N m s^2, momentConstant 0.016 m x motorConstant
rotor_speed_min: 0.0                 # rad/s (PX4 idles the motors at 150 once armed: SIM_GZ_EC_MIN)
rotor_speed_max: 1000.0              # rad/s, maxRotVelocity
motor_time_constant_up: 0.0125       # s, timeConstantUp
motor_time_constant_down: 0.025      # s, timeConstantDown
rotors:                              # rotor_0 ... rotor_3 of x500_base, m (z 0.06 above the base link)
  - {position: [0.174, -0.174, 0.06], spin: ccw}
  - {position: [-0.174, 0.174, 0.06], spin: ccw}
  - {position: [0.174, 0.174, 0.06], spin: cw}
  - {position: [-0.174, -0.174, 0.06], spin: cw}
