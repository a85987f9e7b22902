# The cross-check of the model against independent plants (issue 11, docs/plants.md): the paper's drone
# and scenario with the torques as body torques (the rigid body MuJoCo and RotorPy integrate), no drag
# (RotorPy's drag is of another form; its aerodynamics are off), so the plants differ from the model only
# in their integration. Without drag the tilted start drifts about 61 m sideways: max_distance is widened
# (the objectives do not involve x and y). Layered on config/quadrotor.yaml.
#   dronetune validate --plant rotorpy --params-file config/plant_check.yaml --gains conventional --json
#   dronetune validate --plant mujoco --params-file config/plant_check.yaml --gains conventional --json
/**:
  ros__parameters:
    torque_input: body        # euler: MuJoCo and RotorPy apply W(eta)^-T tau instead
    drag: [0.0, 0.0, 0.0]
    max_distance: 1000.0      # m
/**/simulator:
  ros__parameters:
    rotorpy:
      aero: false             # no parasitic or rotor drag, inflow, translational lift
      motor_lag: false        # rotor speeds at their commands at once
      wind: false
    mujoco:
      integrator: RK4
      drag: false
