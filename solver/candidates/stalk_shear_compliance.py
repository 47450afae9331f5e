from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "stalk_shear_compliance",
    "a stalk softer in shear and torsion than the isotropic estimate: a fibrous plant stalk is "
    "strongly anisotropic, so the twist and the bending shear load the layer more slowly",
    (ParameterSpec("stalk_shear_modulus_MPa", 2.0, 50.49, 50.49, "MPa",
                   "Table 2 derives G = 50.49 MPa from E and Poisson 0.4 (isotropic, the upper bound); "
                   "longitudinal-shear moduli of green plant tissue are often a small fraction of E (E/70 = 2 MPa)"),),
)
