from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "stalk_hardening",
    "linear hardening of the stalk's fibres after first yield: how much the stalk stretches "
    "plastically before the layer fails (the travel, hence the fracture time and failure displacement)",
    (ParameterSpec("stalk_hardening_modulus_MPa", 5.0, 200.0, 24.2, "MPa",
                   "Table 2 gives yield 3.14 and failure 5.56 MPa but no failure strain. The modulus must be "
                   "positive for the stalk to reach its measured failure stress at all (0, perfectly plastic, "
                   "contradicts Table 2 and lets a 0 deg pull neck the stalk without end); 5 MPa = failure at a "
                   "plastic strain of 0.48, 200 MPa = 0.012; the default is the secant over 0.1"),),
)
