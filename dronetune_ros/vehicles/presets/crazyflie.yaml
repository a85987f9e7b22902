# Bitcraze Crazyflie 2.x. Rotor constants, limits, layout and mass as RotorPy 3.0 describes it
# (rotorpy/vehicles/crazyflie_params.py: k and b after Forster 2015, "System Identification of the
# Crazyflie 2.0 Nano Quadrocopter", ETH Zurich; its note: k inferred from 14.5 g of thrust at 2500 rad/s);
# the motor time constant of Eschmann et al. 2024, "Data-Driven System Identification of Quadrotors
# Subject to Motor Delays" (arXiv 2404.07837, the arplaboratory data-driven-system-identification
# dataset), which RotorPy also uses: 72 ms, not the 150 ms other simulators assume (gym-pybullet-drones
# PR #219). Where the sources differ: RotorPy's inertia (1.43e-5, 1.43e-5, 2.89e-5, after Landry 2015)
# is not a rigid body's (Izz > Ixx + Iyy, which this loader refuses), so the inertia is the diagonal of
# Forster's identified tensor as Bitcraze's firmware ships it (physical_constants.c: 16.6e-6, 16.6e-6,
# 29.3e-6, products 0.83e-6, 0.72e-6, 1.8e-6 left out: 3-6 % of the diagonal, and the model's body is
# principal-axis); the mass is RotorPy's 30 g (Bitcraze lists 27 g for a bare 2.1).
name: crazyflie
mass: 0.030                          # kg, RotorPy
inertia: [16.6e-6, 16.6e-6, 29.3e-6] # kg m^2, Forster's diagonal (Bitcraze firmware)
drag: [0.007334, 0.007334, 0.005404] # kg/s, RotorPy's rotor drag k_d 10.2506e-7 (in plane) and induced inflow
                                     # k_z 7.553e-7 (axial), linearised at hover: 4 k w_hover, w_hover 1788.6 rad/s
thrust_coefficient: 2.3e-8           # N s^2, Forster 2015 via RotorPy (k_eta)
torque_coefficient: 7.8e-10          # N m s^2, Forster 2015 via RotorPy (k_m)
rotor_speed_min: 0.0                 # rad/s, RotorPy
rotor_speed_max: 2500.0              # rad/s, RotorPy
motor_time_constant_up: 0.072        # s, Eschmann et al. 2024 (RotorPy's tau_m)
motor_time_constant_down: 0.072      # s
rotors:                              # X layout, arm 0.043 m (RotorPy's d); RotorPy's rotor_directions
  - {position: [0.03040559, 0.03040559, 0.0], spin: cw}     # [1, -1, 1, -1]: +1 turns the body ccw, a cw rotor
  - {position: [0.03040559, -0.03040559, 0.0], spin: ccw}
  - {position: [-0.03040559, -0.03040559, 0.0], spin: cw}
  - {position: [-0.03040559, 0.03040559, 0.0], spin: ccw}
