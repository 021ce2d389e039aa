"""Facts of Leblicq et al. 2015 that the truths and cases use: the tubes of
Table 1 and the fitted parameter sets of Table 2 (seven segments, 20
springs), in the units of a tubedem model file (docs/diagnose.md § 3: kb
N/m, p_ov 1/m^2, angles in degrees, b rad/rad, b2 rad)."""

# Table 1: outer diameter and wall (mm), Young's modulus (Pa), Poisson's
# ratio as tubedem's Table 2 scenes write it, density (kg/m^3).
TUBES = {
    "Cu8.24": dict(D=8.24, t=0.64, E=120e9, nu=0.34, rho=8960.0),
    "Cu10.16": dict(D=10.16, t=0.76, E=120e9, nu=0.34, rho=8960.0),
    "Cu15.05": dict(D=15.05, t=0.86, E=120e9, nu=0.34, rho=8960.0),
    "PVC16": dict(D=16.0, t=1.49, E=3.38e9, nu=0.38, rho=1400.0),
    "PVC20": dict(D=20.0, t=1.62, E=3.38e9, nu=0.38, rho=1400.0),
}

# Table 2: label -> (tube, span mm, parameters)
_P = ("kb_N_m", "p_ov_per_m2", "theta_b_deg", "b", "theta_b2_deg", "b2_rad")
_ROWS = [
    ("Cu200-12.9", "Cu8.24", 200, (0.945e6, 0.0029, 1.21, 112.4, 2.13, 0.0176)),
    ("Cu200-13.4", "Cu10.16", 200, (1.34e6, 0.0025, 1.22, 117.9, 1.97, 0.0143)),
    ("Cu200-17.4", "Cu15.05", 200, (1.592e6, 0.0024, 1.22, 144.3, 2.05, 0.0130)),
    ("Cu300-12.9", "Cu8.24", 300, (0.666e6, 0.0031, 2.64, 82.4, 3.31, 0.0166)),
    ("Cu300-13.4", "Cu10.16", 300, (1.20e6, 0.0022, 1.53, 123.8, 2.87, 0.0151)),
    ("Cu300-17.4", "Cu15.05", 300, (1.34e6, 0.0023, 1.23, 144.8, 2.73, 0.0132)),
    ("PVC200-10.7", "PVC16", 200, (0.242e6, 0.0032, 0.55, 107.3, 1.06, 0.0320)),
    ("PVC200-12.3", "PVC20", 200, (0.295e6, 0.0028, 0.49, 119.8, 0.98, 0.0249)),
    ("PVC300-10.7", "PVC16", 300, (0.241e6, 0.0031, 0.65, 123.8, 0.97, 0.0339)),
    ("PVC300-12.3", "PVC20", 300, (0.249e6, 0.0030, 0.85, 130.4, 1.02, 0.0294)),
]
TABLE2 = [(label, tube, span, dict(zip(_P, vals))) for label, tube, span, vals in _ROWS]
PARAMS = _P


def table2(label):
    for row in TABLE2:
        if row[0] == label:
            return row
    raise KeyError(label)
