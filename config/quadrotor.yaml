# The quadrotor shared by the simulator and controller nodes: the paper's simulation table
# (m, g, l, I, A) and Luukkonen's (2011) rotor constants. Loaded by every node under /**.
/**:
  ros__parameters:
    mass: 0.468                # kg
    gravity: 9.81              # m/s^2
    arm_length: 0.225          # m, rotor to centre of mass
    inertia: [4.856e-3, 4.856e-3, 8.801e-3]   # Ixx Iyy Izz, kg m^2
    drag: [0.25, 0.25, 0.25]   # Ax Ay Az, kg/s
    rotor_model: false         # map thrust/torques through rotor speeds with limits
    thrust_coefficient: 2.980e-6   # k, N s^2
    torque_coefficient: 1.140e-7   # b, N m s^2
    rotor_speed_min: 0.0       # rad/s
    rotor_speed_max: 1000.0    # rad/s
    torque_input: euler        # euler: tau are generalised forces on the Euler angles (Luukkonen, the paper's);
                               # body: torques about the body axes (Newton-Euler; docs/plants.md)
    # The paper's scenario: start 1 m below the reference, tilted -0.7 rad on every axis.
    dt: 0.01                   # s, control period (command held over each step)
    duration: 10.0             # s
    substeps: 1                # RK4 steps per control step
    initial_position: [0.0, 0.0, -1.0]
    initial_attitude: [-0.7, -0.7, -0.7]   # phi theta psi, rad
    reference: [0.0, 0.0, 0.0, 0.0]        # phi_d theta_d psi_d z_d
    weights: [1.0, 1.0, 1.0, 1.0]          # aggregated cost weights (phi theta psi z)
    max_tilt: 1.4              # rad, divergence: tilt towards the 1/cos singularity
    max_yaw_error: 6.283185307179586   # rad, divergence: yaw run away
    max_distance: 50.0         # m, divergence: position run away
