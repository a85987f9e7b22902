"""The layout of a reference row: what a controller is given to follow at a step, per drone.

Every controller reads the first four entries (phi_d, theta_d, psi_d, z_d: the attitude and altitude setpoints
of the recoveries, steps and doublets); a mission (``MISSION`` 1) adds the trajectory an outer position loop
follows, world ENU: position x_d, y_d (z_d above), velocity and acceleration, and the unit horizontal tangent
(tx, ty) of the path along which the along-track error is measured. On a mission phi_d and theta_d are unused and
psi_d is the yaw to hold. Outside missions x_d = y_d = 0 (the divergence distance is measured from there, as
before missions existed), the rest 0 and the tangent (1, 0).
"""
REFERENCE = ('phi', 'theta', 'psi', 'z', 'x', 'y', 'vx', 'vy', 'vz', 'ax', 'ay', 'az', 'tx', 'ty', 'mission')
(PHI, THETA, PSI, Z, X, Y, VX, VY, VZ, AX, AY, AZ, TX, TY, MISSION) = range(len(REFERENCE))
NR = len(REFERENCE)
#: A row of what a controller observes: the measured state (12), then the reference row.
OBSERVATION = 12 + NR
