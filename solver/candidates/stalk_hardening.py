from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "stalk_hardening",
    "linear hardening of the stalk's fibres after first yield: how much the stalk stretches "
    "plastically before the layer fails (the travel, hence the fracture time and failure displacement)",
    (ParameterSpec("stalk_hardening_modulus_MPa", 0.0, 200.0, 24.2, "MPa",
                   "Table 2 gives yield 3.14 and failure 5.56 MPa but no failure strain: 0 = perfectly plastic; "
                   "200 MPa = failure at a plastic strain of 0.012; the default is the secant over 0.1"),),
)
