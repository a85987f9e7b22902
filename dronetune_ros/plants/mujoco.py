"""The MuJoCo plant: each drone a free rigid body in MuJoCo, pushed by its thrust and body torques.

One MuJoCo model holds all N drones as independent free bodies (no geoms, so no contacts), so one
``mj_step`` advances the whole batch in MuJoCo's C code. A drone's thrust acts along its body z axis
and its torques about its body axes through site actuators (``gear`` 0 0 1 0 0 0, ...), which turn
with the body inside MuJoCo's integrator stages; the model's linear drag in the wind, -A (v - w),
is an external force (``xfrc_applied``) held over each MuJoCo step. With ``torque_input: euler`` the
commanded torques are generalised forces on the Euler angles and the body receives W(eta)^-T tau,
mapped again at every MuJoCo step; with ``body`` it receives tau. MuJoCo's free joint keeps a unit
quaternion (w first) and body-frame angular velocity; ``frames.py`` converts both ways.
"""
from __future__ import annotations

import mujoco
import numpy as np

from . import frames
from .external import ExternalPlant
from ..schema import NON_NEGATIVE
from .protocol import Option

INTEGRATORS = ('RK4', 'Euler', 'implicit', 'implicitfast')


#: The least moment of inertia the plant takes, about a millionth of the Crazyflie's 1.4e-5 kg m^2: the paper's
#: drone with inertia factors of 1e-8 (4.9e-11 kg m^2) flies in MuJoCo, with 1e-10 (4.9e-13) its accelerations
#: stop being finite.
MIN_INERTIA = 1e-11


class MujocoPlant(ExternalPlant):
    """Free rigid bodies in MuJoCo; a scenario's true mass, inertia and drag are its bodies'."""

    NAME = 'mujoco'
    OPTIONS = {
        'integrator': Option('RK4', "MuJoCo's integrator (RK4 as the model's; Euler is semi-implicit)",
                             choices=INTEGRATORS),
        'substeps': Option(0, "MuJoCo steps per control step (0: the model's substeps)", range=NON_NEGATIVE),
        'drag': Option(True, "the model's linear drag in the wind, -A (v - w), as an external force"),
    }

    def _build(self) -> None:
        for j in range(self.per):
            p = self.true_params(j)
            if p['rotor_model']:
                raise ValueError("plant 'mujoco' applies thrust and torques directly: rotor_model must be false "
                                 '(rotor limits and motor lag: the model or the rotorpy plant)')
            a, b, c = sorted(p['inertia'])
            if a < MIN_INERTIA:
                raise ValueError(f'scenario {self.arrays.labels[j]}: inertia {p["inertia"]} has a moment below '
                                 f'{MIN_INERTIA:g} kg m^2, which MuJoCo cannot integrate (its accelerations stop being '
                                 "finite): narrow the scenarios' inertia factors")
            if a + b < c:
                raise ValueError(f'scenario {self.arrays.labels[j]}: inertia {p["inertia"]} is no rigid body\'s (the two '
                                 'smaller moments must add up to the largest); MuJoCo refuses it: narrow the '
                                 'scenarios\' inertia factors')
        steps = int(self.options['substeps']) or self.scenario.substeps
        self._substeps, self._h = steps, self.scenario.dt / steps
        self.model = mujoco.MjModel.from_xml_string(self._xml())
        self.data = mujoco.MjData(self.model)
        plants = [self.true_params(j) for j in self.scenario_of]
        self._body = np.array([p['torque_input'] == 'body' for p in plants])
        self._drag = np.array([p['drag'] for p in plants]) if self.options['drag'] else np.zeros((self.n_drones, 3))

    def _xml(self) -> str:
        bodies, actuators = [], []
        for i, j in enumerate(self.scenario_of):
            p = self.true_params(j)
            inertia = ' '.join(repr(float(v)) for v in p['inertia'])
            bodies.append(f'<body name="drone{i}"><freejoint/><inertial pos="0 0 0" mass="{p["mass"]!r}" '
                          f'diaginertia="{inertia}"/><site name="s{i}"/></body>')
            actuators += [f'<general site="s{i}" gear="{gear}"/>' for gear in
                          ('0 0 1 0 0 0', '0 0 0 1 0 0', '0 0 0 0 1 0', '0 0 0 0 0 1')]
        gravity = self.true_params(0)['gravity']
        return (f'<mujoco model="dronetune"><option timestep="{self._h!r}" integrator="{self.options["integrator"]}" '
                f'gravity="0 0 {-gravity!r}"/><worldbody>{"".join(bodies)}</worldbody>'
                f'<actuator>{"".join(actuators)}</actuator></mujoco>')

    # qpos per drone: x y z, qw qx qy qz; qvel: world linear velocity, body angular velocity.
    def _views(self):
        n = self.n_drones
        return self.data.qpos.reshape(n, 7), self.data.qvel.reshape(n, 6), self.data.ctrl.reshape(n, 4)

    def _start(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        qpos, qvel, _ = self._views()
        p, v, q, w = frames.rigid_body(self.states)
        qpos[:, 0:3], qpos[:, 3] = p, q[:, 3]
        qpos[:, 4:7] = q[:, 0:3]
        qvel[:, 0:3], qvel[:, 3:6] = v, w
        mujoco.mj_forward(self.model, self.data)

    def _advance(self, live, acted, wind):
        qpos, qvel, ctrl = self._views()
        frozen = np.setdiff1d(np.arange(self.n_drones), live)
        held = qpos[frozen].copy(), qvel[frozen].copy()
        ctrl[:] = 0.0
        force = self.data.xfrc_applied[1:].reshape(self.n_drones, 6)
        force[:] = 0.0
        psi = self.states[live, 8]
        for _ in range(self._substeps):
            eta = frames.euler(np.concatenate([qpos[live, 4:7], qpos[live, 3:4]], axis=1), psi)
            ctrl[live, 0] = acted[:, 0]
            ctrl[live, 1:4] = frames.body_torques(eta, acted[:, 1:4], self._body[live])
            force[live, 0:3] = -self._drag[live] * (qvel[live, 0:3] - wind)
            mujoco.mj_step(self.model, self.data)
            qpos[frozen], qvel[frozen] = held
            psi = eta[:, 2]
        if self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            raise RuntimeError('MuJoCo reset the episode: a drone\'s acceleration stopped being finite')
        q = np.concatenate([qpos[live, 4:7], qpos[live, 3:4]], axis=1)
        return frames.model_states(qpos[live, 0:3], qvel[live, 0:3], q, qvel[live, 3:6], self.states[live, 8])
