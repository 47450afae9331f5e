"""The fruit's tilt held (chuck) or free (wire rope), a switch the base model has: metadata only."""
from . import EffectSpec, ParameterSpec

EFFECT = EffectSpec(
    "fruit_tilt",
    "whether the grip holds the fruit's attitude (a stiff claw or chuck: 0) or lets the fruit and "
    "stalk swing into line with the pull (a wire rope, which transmits no moment: 1)",
    (ParameterSpec("fruit_tilt_free", 0.0, 1.0, 1.0, "",
                   "Section 2.6 (wire rope, no moment) against Section 3.2 (three-jaw chuck on servos)",
                   choices=(0.0, 1.0)),),
)
