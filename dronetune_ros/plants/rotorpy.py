"""The RotorPy plant: each drone a RotorPy ``Multirotor`` (UPenn, MIT licence) taking collective thrust and
body moments (``control_abstraction='cmd_ctbm'``).

RotorPy builds its vehicle from the paper's constants in a "+" layout (rotor 1 on +x, 2 on -y, 3 on
-x, 4 on +y; yaw torques -b, +b, -b, +b: the model's mixer), allocates the thrust and moments to
rotor speeds, clips them to its limits, lets the speeds lag their commands, computes its
aerodynamic wrench and integrates the rigid body with ``scipy.integrate.solve_ivp`` (RK45) over each
control step. RotorPy is unbatched (its batched variant needs torch): the drones are stepped one
after another, about five times faster than real time each.

Its own physics, as options: ``aero`` (parasitic drag, rotor drag, induced inflow, translational
lift, flapping), ``motor_lag`` (rotor speeds follow their commands with a time constant: the
scenario's ``motor_time_constant`` if it has one, else ``motor_time_constant``) and ``wind`` (the
scenario's air velocity, mean wind, Dryden turbulence and gusts drawn by the core, enters RotorPy's
wind state; it acts through the aerodynamics only). RotorPy's own Dryden model imports torch and is
not used. The rotor drag coefficients are the model's linear drag at hover, A / (4 w_hover), so with
``aero`` the horizontal drag of a hovering drone is the model's. Rotor limits are the model's with
``rotor_model`` (else 0 to unbounded: a rotor cannot push). With ``torque_input: euler`` the
commanded torques are mapped to body moments by W(eta)^-T at every substep.
"""
from __future__ import annotations

import math

import numpy as np
from rotorpy.vehicles.multirotor import Multirotor

from . import frames
from .external import ExternalPlant
from ..schema import NON_NEGATIVE, POSITIVE
from ..vehicles import allocation
from .protocol import Option

#: The AscTec Hummingbird's frame drag and translational lift (RotorPy's default vehicle, 0.5 kg).
HUMMINGBIRD_AERO = {'c_Dx': 0.5e-2, 'c_Dy': 0.5e-2, 'c_Dz': 1e-2, 'k_h': 3.39e-3, 'tau_m': 0.005}


def hover_speed(p: dict) -> float:
    """The mean rotor speed that holds a drone of true parameters ``p`` (``unpack_params``) in the air, rad/s."""
    return math.sqrt(p['mass'] * p['gravity'] / (4.0 * p['thrust_coefficient']))


def hover_speeds(p: dict) -> np.ndarray:
    """Each rotor's speed in a level hover, from the drone's allocation (its own rotors, or the ``+`` layout)."""
    rotors = p['rotors'] or allocation.plus_layout(p['arm_length'])
    A = allocation.matrix(rotors, p['thrust_coefficient'], p['torque_coefficient'])
    return np.sqrt(allocation.mixer(A) @ np.array([p['mass'] * p['gravity'], 0.0, 0.0, 0.0]))


def rotor_layout(p: dict) -> dict:
    """RotorPy's ``rotor_pos`` and ``rotor_directions`` of the drone's rotors (FLU, as RotorPy's body frame;
    RotorPy's direction +1 yaws the body ccw: a cw rotor, our spin -1)."""
    rotors = np.asarray(p['rotors'] or allocation.plus_layout(p['arm_length'])).reshape(4, 3)
    return {'rotor_pos': {f'r{i + 1}': np.array([x, y, 0.0]) for i, (x, y, _) in enumerate(rotors)},
            'rotor_directions': -rotors[:, 2].astype(int)}


class RotorPyPlant(ExternalPlant):
    """RotorPy multirotors; a scenario's true mass, inertia, rotor constants and drag factors are its vehicle's."""

    NAME = 'rotorpy'
    OPTIONS = {
        'aero': Option(True, "RotorPy's aerodynamic wrench: parasitic drag, rotor drag (H force), induced inflow, "
                             'translational lift, flapping'),
        'motor_lag': Option(True, 'rotor speeds follow their commands as a first-order lag (off: at once)'),
        'motor_time_constant': Option(HUMMINGBIRD_AERO['tau_m'], "the lag's time constant where the scenario gives "
                                      "none (the Hummingbird's; > 0: motor_lag false for none)", unit='s',
                                      range=POSITIVE),
        'wind': Option(True, "the scenario's air velocity enters RotorPy's wind state (acts through aero only)"),
        'parasitic_drag': Option([HUMMINGBIRD_AERO['c_Dx'], HUMMINGBIRD_AERO['c_Dy'], HUMMINGBIRD_AERO['c_Dz']],
                                 "c_Dx c_Dy c_Dz: quadratic frame drag on the body axes (the Hummingbird's)",
                                 unit='N/(m/s)^2', range=NON_NEGATIVE, length=3),
        'translational_lift': Option(HUMMINGBIRD_AERO['k_h'], 'k_h: extra thrust per (m/s)^2 of in-plane airspeed '
                                                              "(the Hummingbird's)", unit='kg/m', range=NON_NEGATIVE),
        'flapping': Option(0.0, 'k_flap: rotor flapping moment', unit='N m / (rad m/s)', range=NON_NEGATIVE),
        'rtol': Option(1e-3, "relative tolerance of RotorPy's solve_ivp (its default)", range=NON_NEGATIVE),
        'atol': Option(1e-6, "absolute tolerance of RotorPy's solve_ivp (its default)", range=NON_NEGATIVE),
    }

    def _build(self) -> None:
        o = self.options
        plants = [self.true_params(j) for j in range(self.per)]
        self._vehicles = [self._vehicle(p) for p in plants]
        #: Per scenario: each rotor's speed in a hover (within the limits), where the episode starts.
        self._hover = [np.clip(hover_speeds(p), v.rotor_speed_min, v.rotor_speed_max)
                       for p, v in zip(plants, self._vehicles)]
        self._body = np.array([self.true_params(j)['torque_input'] == 'body' for j in self.scenario_of])
        self._substeps = self.scenario.substeps
        self._integrator = {'method': 'RK45', 'rtol': o['rtol'], 'atol': o['atol']}
        for vehicle in self._vehicles:
            vehicle.integrator_kwargs = self._integrator

    def _vehicle(self, p: dict) -> Multirotor:
        """A RotorPy multirotor of a scenario's true constants and the vehicle's rotors (the paper's: "+")."""
        o, k = self.options, p['thrust_coefficient']
        hover = hover_speed(p)
        limits = (p['rotor_speed_min'], p['rotor_speed_max']) if p['rotor_model'] else (0.0, math.inf)
        nominal = self.arrays.params.drag
        factors = [d / n if n > 0 else 1.0 for d, n in zip(p['drag'], nominal)]
        params = {
            'mass': p['mass'], 'Ixx': p['inertia'][0], 'Iyy': p['inertia'][1], 'Izz': p['inertia'][2],
            'Ixy': 0.0, 'Iyz': 0.0, 'Ixz': 0.0, 'num_rotors': 4,
            **rotor_layout(p),
            'c_Dx': o['parasitic_drag'][0] * factors[0], 'c_Dy': o['parasitic_drag'][1] * factors[1],
            'c_Dz': o['parasitic_drag'][2] * factors[2],
            'k_eta': k, 'k_m': p['torque_coefficient'],
            'k_d': 0.5 * (p['drag'][0] + p['drag'][1]) / (4.0 * hover), 'k_z': p['drag'][2] / (4.0 * hover),
            'k_h': o['translational_lift'], 'k_flap': o['flapping'],
            'tau_m': p['motor_time_constant'] or o['motor_time_constant'],
            'rotor_speed_min': limits[0], 'rotor_speed_max': limits[1], 'motor_noise_std': 0.0,
        }
        return Multirotor(params, control_abstraction='cmd_ctbm', aero=bool(o['aero']))

    def _start(self) -> None:
        p, v, q, w = frames.rigid_body(self.states)
        self._rotorpy = []
        for i, j in enumerate(self.scenario_of):
            hover = self._hover[j].copy()
            self._rotorpy.append({'x': p[i], 'v': v[i], 'q': q[i], 'w': w[i], 'wind': np.zeros(3),
                                  'rotor_speeds': hover})
            self.rotor_speeds[i] = hover

    def _advance(self, live, acted, wind):
        h, lag, blow = self.scenario.dt / self._substeps, self.options['motor_lag'], self.options['wind']
        out = np.empty((len(live), 12))
        for n, i in enumerate(live):
            vehicle, state = self._vehicles[i % self.per], self._rotorpy[i]
            state['wind'] = wind[n] if blow else np.zeros(3)
            psi = self.states[i, 8]
            for sub in range(self._substeps):
                eta = frames.euler(state['q'], psi)
                control = {'cmd_thrust': acted[n, 0],
                           'cmd_moment': frames.body_torques(eta, acted[n, 1:4], self._body[i])}
                wanted = vehicle.get_cmd_motor_speeds(state, control)
                speeds = np.clip(wanted, vehicle.rotor_speed_min, vehicle.rotor_speed_max)
                if sub == 0:
                    self._saturation(i, vehicle, self._hover[i % self.per], control, wanted, speeds)
                if not lag:
                    state['rotor_speeds'] = speeds   # the speed derivative (cmd - speed) / tau_m is then 0
                state = vehicle.step(state, control, h)
                psi = eta[2]
            self._rotorpy[i] = state
            self.rotor_speeds[i] = state['rotor_speeds']
            out[n] = frames.model_states(state['x'][None], state['v'][None], state['q'][None], state['w'][None],
                                         [self.states[i, 8]])[0]
        return out

    def _saturation(self, i, vehicle, hover, control, wanted, speeds) -> None:
        """Whether RotorPy's rotor limits cut drone i's command, and on which axes (phi, theta, psi, z): where
        the clipped speeds' thrust and moments miss the demanded ones by more than a rounding error."""
        self.clipped[i] = bool(np.any(speeds != wanted))
        if not self.clipped[i]:
            self.cut[i] = 0.0
            return
        demanded = np.concatenate([[control['cmd_thrust']], control['cmd_moment']])
        given = vehicle.f_to_TM @ (vehicle.k_eta * speeds ** 2)
        top = vehicle.rotor_speed_max if math.isfinite(vehicle.rotor_speed_max) else 2.0 * float(np.max(hover))
        self.cut[i] = (np.abs(given - demanded)[[1, 2, 3, 0]] > 1e-9 * vehicle.k_eta * top * top).astype(float)
