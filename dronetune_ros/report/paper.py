"""The numbers the paper reports (Shamshirgaran, Javidi, Simon), keyed the way our tables are.

Gains follow GAIN_NAMES order; costs are the aggregated cost (sum of the four tracking errors).
"""

#: Parameter values for simulation (Table II), SI units.
TABLE_II = {'mass': 0.468, 'gravity': 9.81, 'arm_length': 0.225, 'inertia': (4.856e-3, 4.856e-3, 8.801e-3),
            'drag': (0.25, 0.25, 0.25)}

#: Scenario of Section V: start at z0 = -1 with all three Euler angles at -0.7 rad, reference all zero
#: (GAIN_NAMES-independent: (phi_d, theta_d, psi_d, z_d)), every objective weighted 1.
SCENARIO = {'initial_position': (0.0, 0.0, -1.0), 'initial_attitude': (-0.7, -0.7, -0.7),
            'reference': (0.0, 0.0, 0.0, 0.0), 'weights': (1.0, 1.0, 1.0, 1.0)}

#: PD tuning comparison (Table III): search bounds and the conventional (Luukkonen) gains, GAIN_NAMES order.
GAIN_MIN = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
GAIN_MAX = (20.0, 10.0, 10.0, 10.0, 10.0, 10.0, 3.0, 3.0)
GAINS_CONVENTIONAL = (6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5)

#: The algorithm settings the paper states (eqs. 10-12, Section V-B), by our registry names; a setting
#: absent here is not in the paper. Eq. 10 is given for MOBBO and eq. 11 for MOPSO; both describe the
#: aggregation runs too. The paper's I_t = 30 is read as 30 evaluated generations.
ALGORITHM_SETTINGS = {
    'aggregate_bbo': {'population_size': 50, 'iterations': 30, 'elites': 2, 'emigration': 'linear',
                      'weights': (1.0, 1.0, 1.0, 1.0)},
    'aggregate_pso': {'population_size': 50, 'iterations': 30, 'w': 0.5, 'w_damping': 0.99, 'c1': 2.0, 'c2': 2.0,
                      'weights': (1.0, 1.0, 1.0, 1.0)},
    'vebbo': {'population_size': 50, 'iterations': 30, 'elites': 2, 'emigration': 'linear'},
    'nsbbo': {'population_size': 50, 'iterations': 30, 'elites': 2, 'emigration': 'linear'},
    'vepso': {'population_size': 50, 'iterations': 30, 'w': 0.5, 'w_damping': 0.99, 'c1': 2.0, 'c2': 2.0,
              'grids': 7, 'inflation': 0.1, 'leader_pressure': 2.0, 'deletion_pressure': 2.0, 'mutation_rate': 0.1},
    'nspso': {'population_size': 50, 'iterations': 30, 'w': 0.5, 'w_damping': 0.99, 'c1': 2.0, 'c2': 2.0,
              'grids': 7, 'inflation': 0.1, 'leader_pressure': 2.0, 'deletion_pressure': 2.0, 'mutation_rate': 0.1},
}
#: The sequential-vs-parallel run (Section V-C): population 32, 30 iterations, linear emigration.
TIMING_RUN = {'population_size': 32, 'iterations': 30, 'emigration': 'linear'}

#: Trials behind Table III's mean gains and the mean trajectories of Figs. 3-7.
TRIALS = 5

#: PD tuning comparison: mean gains over 5 trials after 30 iterations.
GAINS_PSO = (14.015, 10.0, 2.7624, 10.0, 6.4304, 10.0, 3.0, 2.7755)
GAINS_BBO = (19.7704, 9.6322, 3.04, 9.6105, 1.49, 9.9945, 2.8141, 2.89)

#: Final mean best cost over 5 trials (text of Section V-A) and the conventional controller's.
FINAL_COST = {'bbo': 0.2701, 'pso': 0.2646}
CONVENTIONAL_COST = 0.3911

#: Run time of BBO, population 32, 30 iterations (MATLAB, i5-8300H, 4 physical cores).
RUNTIME_S = {'sequential': 1505.0, 'parallel': 930.0}

#: Repeatability over 10 trials: (min, max, avg, std).
REPEATABILITY = {'bbo': (0.2674, 0.2804, 0.2713, 0.0040), 'pso': (0.2645, 0.2672, 0.2656, 0.0009)}

#: Cost against population size (30 iterations): {size: (BBO, PSO)}.
POPULATION = {10: (0.3021, 0.2698), 25: (0.2743, 0.2658), 50: (0.2722, 0.2656),
              60: (0.2730, 0.2650), 80: (0.2688, 0.2657), 100: (0.2673, 0.2649)}

#: BBO against the emigration function, 10 runs: {function: (avg, std)}.
EMIGRATION = {'linear': (0.2696, 0.0014), 'sinusoidal': (0.3037, 0.0109)}

#: PSO against (c1, c2), 10 runs: {(c1, c2): (avg, std)}.
C1C2 = {(3.0, 2.0): (0.2657, 0.0006), (2.0, 3.0): (0.2653, 0.0005), (2.0, 2.0): (0.2656, 0.0009),
        (2.0, 1.0): (0.2663, 0.0007), (1.0, 2.0): (0.2655, 0.0006)}

#: PSO against the inertia weight w, 10 runs: {w: (avg, std)}.
INERTIA = {0.5: (0.2650, 0.0003), 0.2: (0.2645, 0.0004), -0.2: (0.2645, 0.0002), -0.7: (0.2646, 0.0007)}

#: Multi-objective algorithms, in the paper's table order.
MOO_ALGORITHMS = ('vebbo', 'nsbbo', 'vepso', 'nspso')

#: Relative coverage, one run each: {(covering, covered): (points of `covered` dominated, size of `covered`)}.
COVERAGE = {
    ('vebbo', 'nsbbo'): (3, 45), ('vebbo', 'vepso'): (7, 20), ('vebbo', 'nspso'): (0, 20),
    ('nsbbo', 'vebbo'): (15, 47), ('nsbbo', 'vepso'): (5, 20), ('nsbbo', 'nspso'): (0, 20),
    ('vepso', 'vebbo'): (1, 47), ('vepso', 'nsbbo'): (0, 45), ('vepso', 'nspso'): (6, 20),
    ('nspso', 'vebbo'): (21, 47), ('nspso', 'nsbbo'): (0, 45), ('nspso', 'vepso'): (0, 20),
}
#: "Tot. % of Dom. Pts." row: share of each front dominated by the other three.
TOTAL_DOMINATED = {'vebbo': 0.79, 'nsbbo': 0.07, 'vepso': 0.35, 'nspso': 0.30}

#: Normalized hypervolume (smaller is better) and number of Pareto points, one run each.
NORMALIZED_HV = {'vebbo': (0.0024, 47), 'nsbbo': (0.0016, 45), 'vepso': (0.0152, 20), 'nspso': (0.0056, 20)}

#: Step response of the mean trajectories as the text reads them off Figs. 4-7 ("about"):
#: {(state, algorithm): (overshoot, rise time s, settling time s)}, None where the paper gives none.
RESPONSE = {('z', 'pso'): (0.05, 1.0, 3.0), ('z', 'bbo'): (0.1, None, None),
            ('theta', 'pso'): (0.05, 0.5, 1.5), ('theta', 'bbo'): (0.05, 0.5, 1.5),
            ('phi', 'pso'): (0.1, None, 2.0), ('phi', 'bbo'): (0.2, None, 4.0)}
