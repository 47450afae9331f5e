from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "stalk_length",
    "a stalk longer or shorter than the mean: the lever of a tangential pull and the stalk's "
    "compliance in series with the layer",
    (ParameterSpec("stalk_length_mm", 10.1, 30.4, 19.3, "mm",
                   "Table 1, 100 Red Fuji apples: 10.1-30.4 mm, mean 19.3 (the tensile stalks of "
                   "Section 2.2.1 were 25.7 +- 3.9 mm)"),),
)
