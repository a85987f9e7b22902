# The paper's drone (the default): its simulation table (m, g, l, I, A) and Luukkonen's (2011,
# "Modelling and control of quadcopter", Aalto University) rotor constants k and b, rotors in the +
# layout rotors 1-4 of Luukkonen's model (rotor 1 on +x spinning ccw, 2 on -y cw, 3 on -x ccw, 4 on +y
# cw). With this layout the model runs its + mixer, so every number of the paper's run is unchanged.
name: paper
mass: 0.468                          # kg, the paper's table
inertia: [4.856e-3, 4.856e-3, 8.801e-3]   # kg m^2, Ixx Iyy Izz, the paper's table
drag: [0.25, 0.25, 0.25]             # kg/s, linear drag Ax Ay Az, the paper's table
thrust_coefficient: 2.980e-6         # N s^2 (thrust = k w^2), Luukkonen
torque_coefficient: 1.140e-7         # N m s^2 (drag torque = b w^2), Luukkonen
rotor_speed_min: 0.0                 # rad/s
rotor_speed_max: 1000.0              # rad/s, the project's default limit (the paper gives none)
motor_time_constant_up: 0.0          # s, none in Luukkonen's model
motor_time_constant_down: 0.0        # s
rotors:                              # body frame FLU (x forward, y left, z up), m; l = 0.225 m (the paper's)
  - {position: [0.225, 0.0, 0.0], spin: ccw}
  - {position: [0.0, -0.225, 0.0], spin: cw}
  - {position: [-0.225, 0.0, 0.0], spin: ccw}
  - {position: [0.0, 0.225, 0.0], spin: cw}
