# The quadrotor shared by the simulator and controller nodes. Loaded by every node under /**.
# The vehicle gives the physical figures (mass, inertia, drag, rotor constants, limits and layout): the
# paper's drone by default (dronetune_ros/vehicles/presets/paper.yaml: the paper's simulation table
# m, l, I, A and Luukkonen's (2011) rotor constants), or crazyflie, x500, or a vehicle file of your own
# (docs/vehicles.md). A physical key given beside it (mass: ..., in this block or a later file) wins.
/**:
  ros__parameters:
    vehicle: paper
    gravity: 9.81              # m/s^2
    rotor_model: false         # map thrust/torques through rotor speeds with limits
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
